//! Raw ZMTP attacks for the tests (feature `test-util`): a peer that
//! completes the NULL handshake and then sends what libzmq would queue
//! without bound, and the process's resident memory to judge the damage.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// A ZMTP 3.0 greeting with the NULL mechanism.
pub fn greeting() -> Vec<u8> {
    crate::guard::zmtp::greeting(b"NULL", false, 0).to_vec()
}

/// The NULL mechanism's READY command for a socket of `socket_type`.
pub fn ready(socket_type: &str) -> Vec<u8> {
    let mut body = vec![5];
    body.extend(b"READY");
    body.push(11);
    body.extend(b"Socket-Type");
    body.extend((socket_type.len() as u32).to_be_bytes());
    body.extend(socket_type.as_bytes());
    let mut cmd = vec![0x04, body.len() as u8];
    cmd.extend(body);
    cmd
}

/// Completes the handshake on `s` as a `socket_type`; false if the other
/// side closed or did not answer within 5 s.
pub fn handshake(s: &mut TcpStream, socket_type: &str) -> bool {
    let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
    let mut theirs = [0u8; 64];
    s.write_all(&greeting()).is_ok()
        && s.read_exact(&mut theirs).is_ok()
        && theirs[0] == 0xff
        && s.write_all(&ready(socket_type)).is_ok()
}

/// What one attacking connection managed before it was closed.
#[derive(Debug, Default, Clone, Copy)]
pub struct Sent {
    /// Bytes written after the handshake.
    pub bytes: u64,
    /// Whether the other side closed the connection before `limit`.
    pub closed: bool,
}

/// Writes `unit` again and again until the other side closes the
/// connection or `limit` bytes are written.
pub fn repeat(s: &mut TcpStream, unit: &[u8], limit: u64) -> Sent {
    let chunk: Vec<u8> = unit
        .iter()
        .copied()
        .cycle()
        .take(unit.len() * (64 * 1024 / unit.len()).max(1))
        .collect();
    let _ = s.set_write_timeout(Some(Duration::from_secs(5)));
    let mut sent = Sent::default();
    while sent.bytes < limit {
        match s.write(&chunk) {
            Ok(0) | Err(_) => {
                sent.closed = true;
                break;
            }
            Ok(n) => sent.bytes += n as u64,
        }
    }
    sent
}

/// An endless multipart message: empty frames, each marked MORE.
pub fn endless_message(s: &mut TcpStream, limit: u64) -> Sent {
    repeat(s, &[0x01, 0x00], limit)
}

/// Distinct subscriptions of `size` bytes each (ZMTP 3.0's form: a message
/// whose first byte is 1), `count` of them at most, until closed.
pub fn subscription_flood(s: &mut TcpStream, size: usize, count: usize) -> Sent {
    let _ = s.set_write_timeout(Some(Duration::from_secs(5)));
    let mut sent = Sent::default();
    let mut frame = vec![0x02];
    frame.extend((size as u64).to_be_bytes());
    frame.push(0x01);
    frame.resize(9 + size, b'x');
    for i in 0..count {
        let tag = (i as u64).to_be_bytes();
        frame[10..18].copy_from_slice(&tag);
        if s.write_all(&frame).is_err() {
            sent.closed = true;
            break;
        }
        sent.bytes += frame.len() as u64;
    }
    sent
}

pub use crate::process::rss;
