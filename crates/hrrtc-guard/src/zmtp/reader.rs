//! The [`Reader`]: one direction of one connection followed as ZMTP, a
//! state machine over the greeting, each frame's flags, size and body,
//! that keeps only the counts and the first bytes of a body it needs.

use super::{Breach, Rules, FLAG_COMMAND, FLAG_LONG, FLAG_MORE, GREETING, NAME_MAX};

#[derive(Debug)]
enum State {
    Greeting { got: usize },
    Flags,
    Size { long: bool, got: usize, size: u64 },
    Body { left: u64 },
}

/// One direction of one connection, read as ZMTP.
#[derive(Debug)]
pub struct Reader {
    rules: Rules,
    state: State,
    greeting: [u8; GREETING],
    flags: u8,
    /// Frames and bytes of the message being read.
    parts: usize,
    bytes: u64,
    /// The first bytes of the current body (a command's name, or a
    /// subscription's leading byte).
    head: [u8; NAME_MAX + 1],
    head_len: usize,
    /// The size of the frame being read.
    size: u64,
    commands: u64,
    subscriptions: u32,
    broken: Option<Breach>,
}

impl Reader {
    pub fn new(rules: Rules) -> Reader {
        Reader {
            rules,
            state: State::Greeting { got: 0 },
            greeting: [0; GREETING],
            flags: 0,
            parts: 0,
            bytes: 0,
            head: [0; NAME_MAX + 1],
            head_len: 0,
            size: 0,
            commands: 0,
            subscriptions: 0,
            broken: None,
        }
    }

    /// Whether the greeting and the first command (the handshake) are in.
    pub fn handshaken(&self) -> bool {
        self.commands > 0
    }

    /// Subscribe and cancel requests read so far.
    pub fn subscriptions(&self) -> u32 {
        self.subscriptions
    }

    /// Reads `bytes`, the next bytes the peer sent. Once a limit is broken
    /// every later call returns the same breach.
    pub fn feed(&mut self, mut bytes: &[u8]) -> Result<(), Breach> {
        if let Some(b) = self.broken {
            return Err(b);
        }
        while !bytes.is_empty() {
            let used = match self.step(bytes) {
                Ok(n) => n,
                Err(b) => {
                    self.broken = Some(b);
                    return Err(b);
                }
            };
            bytes = &bytes[used..];
        }
        Ok(())
    }

    /// Reads from the front of `bytes`, returning how many were used.
    fn step(&mut self, bytes: &[u8]) -> Result<usize, Breach> {
        match &mut self.state {
            State::Greeting { got } => {
                let n = (GREETING - *got).min(bytes.len());
                self.greeting[*got..*got + n].copy_from_slice(&bytes[..n]);
                let before = *got;
                *got += n;
                let now = *got;
                self.check_greeting(before, now)?;
                if now == GREETING {
                    self.state = State::Flags;
                }
                Ok(n)
            }
            State::Flags => {
                let flags = bytes[0];
                if flags & !(FLAG_MORE | FLAG_LONG | FLAG_COMMAND) != 0
                    || (flags & FLAG_COMMAND != 0 && flags & FLAG_MORE != 0)
                {
                    return Err(Breach::Flags);
                }
                if flags & FLAG_COMMAND != 0 && self.parts > 0 {
                    // A command in the middle of a message.
                    return Err(Breach::Flags);
                }
                self.flags = flags;
                self.state = State::Size {
                    long: flags & FLAG_LONG != 0,
                    got: 0,
                    size: 0,
                };
                Ok(1)
            }
            State::Size { long, got, size } => {
                let width = if *long { 8 } else { 1 };
                let n = (width - *got).min(bytes.len());
                for &b in &bytes[..n] {
                    *size = (*size << 8) | u64::from(b);
                }
                *got += n;
                if *got == width {
                    let size = *size;
                    self.begin_frame(size)?;
                    if size == 0 {
                        self.end_frame()?;
                    } else {
                        self.state = State::Body { left: size };
                    }
                }
                Ok(n)
            }
            State::Body { left } => {
                let n = usize::try_from(*left)
                    .unwrap_or(usize::MAX)
                    .min(bytes.len());
                let keep = (self.head.len() - self.head_len).min(n);
                self.head[self.head_len..self.head_len + keep].copy_from_slice(&bytes[..keep]);
                self.head_len += keep;
                *left -= n as u64;
                if *left == 0 {
                    self.end_frame()?;
                }
                Ok(n)
            }
        }
    }

    /// Checks the greeting bytes `before..now` as soon as they arrive, so a
    /// wrong signature is refused before the rest is waited for.
    fn check_greeting(&self, before: usize, now: usize) -> Result<(), Breach> {
        let g = &self.greeting;
        let arrived = |i: usize| before <= i && i < now;
        if arrived(0) && g[0] != 0xFF {
            return Err(Breach::Greeting);
        }
        // Byte 9's low bit tells ZMTP 2+ from ZMTP 1.0's length prefix.
        if arrived(9) && g[9] & 0x01 != 0x01 {
            return Err(Breach::Greeting);
        }
        if arrived(10) && g[10] < 3 {
            return Err(Breach::Greeting);
        }
        if now == GREETING {
            let field = &g[12..32];
            let name_len = field.iter().position(|&b| b == 0).unwrap_or(field.len());
            if &field[..name_len] != self.rules.mechanism
                || field[name_len..].iter().any(|&b| b != 0)
            {
                return Err(Breach::Greeting);
            }
        }
        Ok(())
    }

    fn begin_frame(&mut self, size: u64) -> Result<(), Breach> {
        self.head_len = 0;
        self.size = size;
        if self.flags & FLAG_COMMAND != 0 {
            if size > self.rules.max_command as u64 {
                return Err(Breach::Command);
            }
            return Ok(());
        }
        if self.commands == 0 {
            // The handshake command comes before any message.
            return Err(Breach::Command);
        }
        self.parts += 1;
        self.bytes = self.bytes.saturating_add(size);
        if size > self.rules.max_message as u64 || self.bytes > self.rules.max_message as u64 {
            return Err(Breach::MessageBytes);
        }
        if self.parts > self.rules.max_parts {
            return Err(Breach::MessageParts);
        }
        let more = self.flags & FLAG_MORE != 0;
        if self.rules.subscriber && (more || size > self.rules.max_subscription as u64) {
            return Err(Breach::Subscriptions);
        }
        Ok(())
    }

    fn end_frame(&mut self) -> Result<(), Breach> {
        self.state = State::Flags;
        if self.flags & FLAG_COMMAND != 0 {
            return self.end_command();
        }
        if self.flags & FLAG_MORE == 0 {
            self.parts = 0;
            self.bytes = 0;
            if self.rules.subscriber {
                // ZMTP 3.0 subscriptions: a message whose first byte is 1
                // (subscribe) or 0 (cancel). libzmq's PUB ignores others.
                if self.head_len > 0 && self.head[0] <= 1 {
                    self.count_subscription()?;
                }
            }
        }
        Ok(())
    }

    fn end_command(&mut self) -> Result<(), Breach> {
        let first = self.commands == 0;
        let expected: &[u8] = if self.rules.mechanism == b"NULL" {
            b"READY"
        } else {
            b"HELLO"
        };
        let name = self.command_name();
        if first && name != Some(expected) {
            return Err(Breach::Command);
        }
        let subscription = matches!(name, Some(b"SUBSCRIBE") | Some(b"CANCEL"));
        // ZMTP 3.1's command form holds a topic to the same size as 3.0's
        // message form (the name and its length byte aside).
        let topic = self
            .size
            .saturating_sub(1 + name.map_or(0, |n| n.len() as u64));
        self.commands += 1;
        if subscription && topic + 1 > self.rules.max_subscription as u64 {
            return Err(Breach::Subscriptions);
        }
        if subscription {
            self.count_subscription()?;
        }
        Ok(())
    }

    /// The command name at the head of the body, when it was all kept.
    fn command_name(&self) -> Option<&[u8]> {
        let len = usize::from(*self.head.first()?);
        (len <= NAME_MAX && self.head_len > len).then(|| &self.head[1..1 + len])
    }

    fn count_subscription(&mut self) -> Result<(), Breach> {
        self.subscriptions += 1;
        if self.subscriptions > self.rules.max_subscriptions {
            return Err(Breach::Subscriptions);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::zmtp::{frame, greeting};

    fn rules() -> Rules {
        Rules {
            mechanism: b"NULL",
            max_message: 1000,
            max_parts: 4,
            max_command: 300,
            subscriber: false,
            max_subscription: 64,
            max_subscriptions: 3,
        }
    }

    fn command(name: &[u8], rest: &[u8]) -> Vec<u8> {
        let body = [&[name.len() as u8][..], name, rest].concat();
        frame(FLAG_COMMAND, &body)
    }

    fn ready() -> Vec<u8> {
        command(b"READY", b"\x0bSocket-Type\x00\x00\x00\x03PUB")
    }

    fn open(rules: Rules) -> Reader {
        let mut r = Reader::new(rules);
        r.feed(&greeting(b"NULL", false, 1)).unwrap();
        r.feed(&ready()).unwrap();
        assert!(r.handshaken());
        r
    }

    #[test]
    fn a_well_formed_stream_passes_whatever_the_chunking() {
        let mut bytes = greeting(b"NULL", false, 1).to_vec();
        bytes.extend(ready());
        for _ in 0..10 {
            bytes.extend(frame(FLAG_MORE, b"device"));
            bytes.extend(frame(0, &[7u8; 600]));
            bytes.extend(command(b"PING", b"\x00\x0a"));
        }
        for chunk in [1, 3, 64, 1000, bytes.len()] {
            let mut r = Reader::new(rules());
            for piece in bytes.chunks(chunk) {
                r.feed(piece).unwrap();
            }
            assert!(r.handshaken(), "chunks of {chunk}");
        }
    }

    #[test]
    fn an_endless_message_is_cut_at_its_part_limit() {
        let mut r = open(rules());
        for _ in 0..4 {
            r.feed(&frame(FLAG_MORE, b"")).unwrap();
        }
        assert_eq!(r.feed(&frame(FLAG_MORE, b"")), Err(Breach::MessageParts));
        // Once broken, always broken.
        assert_eq!(r.feed(&frame(0, b"x")), Err(Breach::MessageParts));
    }

    #[test]
    fn a_message_is_bounded_in_bytes_across_its_frames() {
        let mut r = open(rules());
        r.feed(&frame(FLAG_MORE, &[0; 600])).unwrap();
        assert_eq!(r.feed(&frame(0, &[0; 401])), Err(Breach::MessageBytes));
        // The size is refused from the header, before the body arrives.
        let mut r = open(rules());
        let header = &frame(0, &[0; 1001])[..9];
        assert_eq!(r.feed(header), Err(Breach::MessageBytes));
        let mut r = open(rules());
        let mut huge = vec![FLAG_LONG];
        huge.extend_from_slice(&(1u64 << 62).to_be_bytes());
        assert_eq!(r.feed(&huge), Err(Breach::MessageBytes));
    }

    #[test]
    fn whole_messages_reset_the_count() {
        let mut r = open(rules());
        for _ in 0..100 {
            r.feed(&frame(FLAG_MORE, &[0; 300])).unwrap();
            r.feed(&frame(0, &[0; 300])).unwrap();
        }
    }

    #[test]
    fn greetings_of_other_versions_or_mechanisms_are_refused_early() {
        let mut r = Reader::new(rules());
        assert_eq!(r.feed(b"GET / HTTP/1.1\r\n"), Err(Breach::Greeting));
        let mut zmtp1 = greeting(b"NULL", false, 1);
        zmtp1[9] = 0x00;
        assert_eq!(
            Reader::new(rules()).feed(&zmtp1[..10]),
            Err(Breach::Greeting)
        );
        let mut zmtp2 = greeting(b"NULL", false, 1);
        zmtp2[10] = 1;
        assert_eq!(
            Reader::new(rules()).feed(&zmtp2[..11]),
            Err(Breach::Greeting)
        );
        assert_eq!(
            Reader::new(rules()).feed(&greeting(b"PLAIN", false, 1)),
            Err(Breach::Greeting)
        );
        assert_eq!(
            Reader::new(rules()).feed(&greeting(b"NULLX", false, 1)),
            Err(Breach::Greeting)
        );
    }

    #[test]
    fn messages_before_the_handshake_and_odd_flags_are_refused() {
        let mut r = Reader::new(rules());
        r.feed(&greeting(b"NULL", false, 1)).unwrap();
        assert_eq!(r.feed(&frame(0, b"hi")), Err(Breach::Command));
        let mut r = Reader::new(rules());
        r.feed(&greeting(b"NULL", false, 1)).unwrap();
        assert_eq!(r.feed(&command(b"PING", b"")), Err(Breach::Command));
        let mut r = open(rules());
        assert_eq!(r.feed(&[0x08]), Err(Breach::Flags));
        let mut r = open(rules());
        assert_eq!(r.feed(&[FLAG_COMMAND | FLAG_MORE]), Err(Breach::Flags));
        let mut r = open(rules());
        r.feed(&frame(FLAG_MORE, b"a")).unwrap();
        assert_eq!(r.feed(&command(b"PING", b"")), Err(Breach::Flags));
        let mut r = open(rules());
        assert_eq!(r.feed(&command(b"PING", &[0; 400])), Err(Breach::Command));
    }

    #[test]
    fn subscriptions_are_counted_in_both_zmtp_forms_and_bounded() {
        let sub = Rules {
            subscriber: true,
            ..rules()
        };
        let mut r = open(sub);
        r.feed(&frame(0, b"\x01feedback")).unwrap();
        r.feed(&command(b"SUBSCRIBE", b"status")).unwrap();
        r.feed(&frame(0, b"\x00feedback")).unwrap();
        assert_eq!(r.subscriptions(), 3);
        assert_eq!(
            r.feed(&command(b"SUBSCRIBE", b"path")),
            Err(Breach::Subscriptions)
        );
        let mut r = open(sub);
        assert_eq!(
            r.feed(&command(b"SUBSCRIBE", &[b'x'; 64])),
            Err(Breach::Subscriptions),
            "too long a topic in the command form"
        );
        let mut r = open(sub);
        r.feed(&command(b"SUBSCRIBE", &[b'x'; 63])).unwrap();
        let mut r = open(sub);
        assert_eq!(
            r.feed(&frame(0, &[1; 65])),
            Err(Breach::Subscriptions),
            "too long a topic"
        );
        let mut r = open(sub);
        assert_eq!(
            r.feed(&frame(FLAG_MORE, b"\x01a")),
            Err(Breach::Subscriptions),
            "a subscription in parts"
        );
    }
}
