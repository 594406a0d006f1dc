//! Key pairs, and the boxes between two keys: NaCl's crypto_box (X25519,
//! XSalsa20-Poly1305) as libsodium's `crypto_box_easy` lays it out, the
//! 16-byte MAC first, then the ciphertext. CurveZMQ's 24-byte nonces are a
//! fixed prefix naming the command and a per-command tail.

use crypto_box::aead::{Aead, OsRng};
use crypto_box::{PublicKey, SalsaBox, SecretKey};
use curve25519_dalek::montgomery::MontgomeryPoint;
use subtle::ConstantTimeEq;

use super::{CurveError, KEY, MAC};

/// A long-term or transient key pair.
#[derive(Clone)]
pub struct KeyPair {
    pub public: [u8; KEY],
    secret: SecretKey,
}

/// Shows the public key only: a secret key never reaches a log.
impl std::fmt::Debug for KeyPair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // In hex: Z85 is for key files, which the guard does not read.
        let public: String = self.public.iter().map(|b| format!("{b:02x}")).collect();
        f.debug_struct("KeyPair")
            .field("public", &public)
            .finish_non_exhaustive()
    }
}

impl KeyPair {
    pub fn generate() -> KeyPair {
        KeyPair::from_secret(SecretKey::generate(&mut OsRng).to_bytes())
    }

    pub fn from_secret(secret: [u8; KEY]) -> KeyPair {
        let secret = SecretKey::from_bytes(secret);
        KeyPair {
            public: secret.public_key().to_bytes(),
            secret,
        }
    }

    pub fn secret_bytes(&self) -> [u8; KEY] {
        self.secret.to_bytes()
    }

    /// The box between this key pair and `peer`'s public key.
    pub(super) fn with(&self, peer: &[u8; KEY]) -> SalsaBox {
        SalsaBox::new(&PublicKey::from_bytes(*peer), &self.secret)
    }

    /// [`Self::with`] for a key that came from the network: a key of low
    /// order (all zero, say) makes the shared secret all zero whatever this
    /// side's secret, so anyone could open and forge the boxes. libsodium's
    /// `crypto_box_beforenm` refuses it; so does this.
    pub(super) fn with_peer(&self, peer: &[u8; KEY]) -> Result<SalsaBox, CurveError> {
        let shared = MontgomeryPoint(*peer).mul_clamped(self.secret.to_bytes());
        if bool::from(shared.as_bytes().ct_eq(&[0u8; KEY])) {
            return Err(CurveError::WeakKey);
        }
        Ok(self.with(peer))
    }
}

/// The 24-byte nonce `prefix` then `tail` (RFC 26 always makes them add up
/// to 24: a 16-byte prefix and an 8-byte short nonce, or 8 and 16).
fn nonce(prefix: &[u8], tail: &[u8]) -> crypto_box::Nonce {
    let mut n = [0u8; 24];
    n[..prefix.len()].copy_from_slice(prefix);
    n[prefix.len()..].copy_from_slice(tail);
    n.into()
}

/// `plain` boxed with `b` under the nonce `prefix` then `tail`.
pub(super) fn seal(b: &SalsaBox, prefix: &[u8], tail: &[u8], plain: &[u8]) -> Vec<u8> {
    b.encrypt(&nonce(prefix, tail), plain)
        .expect("XSalsa20-Poly1305 encrypts any length a frame can have")
}

/// What `boxed` holds, if it opens with `b` under the nonce `prefix` then
/// `tail`.
pub(super) fn open(
    b: &SalsaBox,
    prefix: &[u8],
    tail: &[u8],
    boxed: &[u8],
) -> Result<Vec<u8>, CurveError> {
    if boxed.len() < MAC {
        return Err(CurveError::Malformed);
    }
    b.decrypt(&nonce(prefix, tail), boxed)
        .map_err(|_| CurveError::Box)
}

/// `N` bytes from the operating system's generator.
pub(super) fn random<const N: usize>() -> [u8; N] {
    use crypto_box::aead::rand_core::RngCore;
    let mut b = [0u8; N];
    OsRng.fill_bytes(&mut b);
    b
}
