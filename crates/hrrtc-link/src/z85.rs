//! Z85 (ZeroMQ RFC 32), the text form of CURVE keys: 4 bytes as 5
//! printable characters, so a 32-byte key is 40 characters. The codec is
//! libzmq's own (`zmq_z85_encode` and `zmq_z85_decode`, through the zmq
//! crate), so keys read and write exactly as libzmq and pyzmq have them.
//!
//! The zmq crate's `z85_decode` drops libzmq's refusal: for a character
//! outside the alphabet, or a group over 2³² − 1, libzmq stops and returns
//! NULL, and the crate returns the bytes decoded so far, zero-filled, as if
//! all were well. A wrong character in a key file would then be a wrong
//! key, not an error. So text counts as Z85 only if its bytes encode back
//! to it: every valid text does (a number under 85⁵ has one 5-digit form),
//! and a refused one cannot (its first bad group is left as zeros, whose
//! form is `00000`, and a bad group is not that).
//!
//! [`encode`], [`decode`] and [`key`] answer `None` for what is not Z85;
//! [`try_encode`], [`try_decode`] and [`try_key`] say why, for the key
//! files' errors.

/// Why bytes or text are not what Z85 takes.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Z85Error {
    #[error("{0} bytes: Z85 encodes a multiple of 4")]
    BytesLength(usize),
    #[error("{0} characters: Z85 text is a multiple of 5")]
    TextLength(usize),
    #[error("a character outside Z85's alphabet, or a group over 2^32 - 1")]
    NotZ85,
    #[error("{0} bytes: a key is 32 (40 characters)")]
    KeyLength(usize),
}

/// `bytes` in Z85; `None` unless their length is a multiple of 4.
pub fn encode(bytes: &[u8]) -> Option<String> {
    try_encode(bytes).ok()
}

/// The bytes `text` encodes, or `None` (see [`try_decode`] for why).
pub fn decode(text: &str) -> Option<Vec<u8>> {
    try_decode(text).ok()
}

/// A 32-byte key from its 40 characters, with any whitespace around them,
/// or `None` (see [`try_key`] for why).
pub fn key(text: &str) -> Option<[u8; 32]> {
    try_key(text).ok()
}

/// `bytes` in Z85, or why not.
pub fn try_encode(bytes: &[u8]) -> Result<String, Z85Error> {
    zmq::z85_encode(bytes).map_err(|_| Z85Error::BytesLength(bytes.len()))
}

/// The bytes `text` encodes, or why it is not Z85.
pub fn try_decode(text: &str) -> Result<Vec<u8>, Z85Error> {
    // The crate itself refuses a length that is not a multiple of 5, and
    // a NUL inside the text.
    let bytes = zmq::z85_decode(text).map_err(|e| match e {
        zmq::DecodeError::BadLength => Z85Error::TextLength(text.chars().count()),
        zmq::DecodeError::NulError(_) => Z85Error::NotZ85,
    })?;
    match try_encode(&bytes) {
        Ok(back) if back == text => Ok(bytes),
        _ => Err(Z85Error::NotZ85),
    }
}

/// A 32-byte key from its 40 characters, with any whitespace around them,
/// or why the text is not one.
pub fn try_key(text: &str) -> Result<[u8; 32], Z85Error> {
    let bytes = try_decode(text.trim())?;
    let len = bytes.len();
    bytes.try_into().map_err(|_| Z85Error::KeyLength(len))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RFC 32's test vector (rfc.zeromq.org/spec/32, "Test Case"): these 8
    /// bytes are "HelloWorld".
    const RFC_32_BYTES: [u8; 8] = [0x86, 0x4F, 0xD2, 0x6F, 0xB5, 0x59, 0xF7, 0x5B];
    const RFC_32_TEXT: &str = "HelloWorld";

    #[test]
    fn the_rfc_32_vector_both_ways() {
        assert_eq!(encode(&RFC_32_BYTES).unwrap(), RFC_32_TEXT);
        assert_eq!(try_encode(&RFC_32_BYTES), Ok(RFC_32_TEXT.to_string()));
        assert_eq!(decode(RFC_32_TEXT).unwrap(), RFC_32_BYTES);
        assert_eq!(try_decode(RFC_32_TEXT), Ok(RFC_32_BYTES.to_vec()));
    }

    #[test]
    fn keys_round_trip() {
        let bytes: Vec<u8> = (0..32u8).map(|i| i.wrapping_mul(37)).collect();
        let text = encode(&bytes).unwrap();
        assert_eq!(text.len(), 40);
        assert_eq!(key(&text).unwrap().to_vec(), bytes);
        assert_eq!(key(&format!("  {text}\n")).unwrap().to_vec(), bytes);
        // The extremes of a group: 0 and 2^32 - 1.
        assert_eq!(decode(&encode(&[0; 4]).unwrap()).unwrap(), [0; 4]);
        assert_eq!(decode("%nSc0").unwrap(), [0xff; 4]);
    }

    #[test]
    fn what_is_not_z85_is_refused() {
        assert_eq!(try_encode(&[0; 3]), Err(Z85Error::BytesLength(3)));
        assert_eq!(try_decode("Hello Worl"), Err(Z85Error::NotZ85), "a space");
        assert_eq!(try_decode("Hello~orld"), Err(Z85Error::NotZ85), "a tilde");
        assert_eq!(try_decode("Héllo"), Err(Z85Error::TextLength(5)), "6 bytes");
        assert_eq!(try_decode("Hell\0World"), Err(Z85Error::NotZ85), "a NUL");
        assert_eq!(try_decode("%nSc1"), Err(Z85Error::NotZ85), "2^32");
        assert_eq!(try_decode("%%%%%"), Err(Z85Error::NotZ85), "far over 2^32");
        assert_eq!(try_decode("HelloWorl"), Err(Z85Error::TextLength(9)));
        assert_eq!(try_key(RFC_32_TEXT), Err(Z85Error::KeyLength(8)));
        assert_eq!(decode("Hello Worl"), None);
        assert_eq!(key(RFC_32_TEXT), None);
    }

    /// Why [`try_decode`] checks its result: the binding says nothing when
    /// libzmq refuses. If this starts failing, the zmq crate passes the
    /// refusal on, and the check is merely redundant.
    #[test]
    fn the_binding_alone_takes_a_bad_character_for_zeros() {
        let silently = zmq::z85_decode("HelloWor~d").expect("no error from the binding");
        assert_eq!(silently, [0x86, 0x4F, 0xD2, 0x6F, 0, 0, 0, 0]);
    }
}
