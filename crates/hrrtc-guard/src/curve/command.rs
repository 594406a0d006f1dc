//! A CURVE command's body: a length-prefixed name, then parts laid end to
//! end; and ERROR, the command that refuses a handshake with a reason.

use super::KEY;

/// The body of the command `name` (length-prefixed), or `None`.
pub(super) fn strip<'a>(body: &'a [u8], name: &[u8]) -> Option<&'a [u8]> {
    let rest = body.strip_prefix(&[name.len() as u8][..])?;
    rest.strip_prefix(name)
}

/// The command `name` with `parts`.
pub(super) fn command(name: &[u8], parts: &[&[u8]]) -> Vec<u8> {
    let mut out = vec![name.len() as u8];
    out.extend_from_slice(name);
    for p in parts {
        out.extend_from_slice(p);
    }
    out
}

/// The key at `at` in `b`, whose length the caller has checked.
pub(super) fn key_at(b: &[u8], at: usize) -> [u8; KEY] {
    b[at..at + KEY].try_into().expect("checked length")
}

/// Whether `body` is an ERROR command, and its reason.
pub fn error_reason(body: &[u8]) -> Option<String> {
    let rest = strip(body, b"ERROR")?;
    let (&len, reason) = rest.split_first()?;
    Some(String::from_utf8_lossy(&reason[..usize::from(len).min(reason.len())]).into_owned())
}

/// An ERROR command with `reason` (cut to the 255 bytes its length byte
/// can say).
pub fn error(reason: &str) -> Vec<u8> {
    let r = &reason.as_bytes()[..reason.len().min(255)];
    command(b"ERROR", &[&[r.len() as u8], r])
}
