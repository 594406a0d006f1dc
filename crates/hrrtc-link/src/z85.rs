//! Z85 (ZeroMQ RFC 32), the text form of CURVE keys: 4 bytes as 5
//! printable characters, so a 32-byte key is 40 characters.

const ALPHABET: &[u8; 85] =
    b"0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

/// `bytes` in Z85; `None` unless its length is a multiple of 4.
pub fn encode(bytes: &[u8]) -> Option<String> {
    if !bytes.chunks_exact(4).remainder().is_empty() {
        return None;
    }
    let mut out = String::with_capacity(bytes.len() / 4 * 5);
    for chunk in bytes.chunks(4) {
        let mut v = u32::from_be_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
        let mut five = [0u8; 5];
        for c in five.iter_mut().rev() {
            *c = ALPHABET[(v % 85) as usize];
            v /= 85;
        }
        out.extend(five.iter().map(|&c| c as char));
    }
    Some(out)
}

/// The bytes `text` encodes; `None` for a length not a multiple of 5, a
/// character outside the alphabet, or a group over 2³² − 1.
pub fn decode(text: &str) -> Option<Vec<u8>> {
    let t = text.as_bytes();
    if !t.chunks_exact(5).remainder().is_empty() {
        return None;
    }
    let mut out = Vec::with_capacity(t.len() / 5 * 4);
    for chunk in t.chunks(5) {
        let mut v: u64 = 0;
        for &c in chunk {
            let d = ALPHABET.iter().position(|&a| a == c)? as u64;
            v = v * 85 + d;
        }
        let v = u32::try_from(v).ok()?;
        out.extend_from_slice(&v.to_be_bytes());
    }
    Some(out)
}

/// A 32-byte key from its 40 characters.
pub fn key(text: &str) -> Option<[u8; 32]> {
    decode(text.trim())?.try_into().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rfc_32_example_and_round_trips() {
        let hello = [0x86, 0x4F, 0xD2, 0x6F, 0xB5, 0x59, 0xF7, 0x5B];
        assert_eq!(encode(&hello).unwrap(), "HelloWorld");
        assert_eq!(decode("HelloWorld").unwrap(), hello);
        let bytes: Vec<u8> = (0..32u8).map(|i| i.wrapping_mul(37)).collect();
        let text = encode(&bytes).unwrap();
        assert_eq!(text.len(), 40);
        assert_eq!(key(&text).unwrap().to_vec(), bytes);
        assert_eq!(encode(&[0; 3]), None);
        assert_eq!(decode("Hello Worl"), None);
        assert_eq!(decode("%%%%%"), None, "over 2^32");
        assert_eq!(key("HelloWorld"), None, "8 bytes, not 32");
    }
}
