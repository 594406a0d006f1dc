//! A WebSocket message of the gateway: the topic as a MessagePack string,
//! then the protocol's payload map, back to back in one binary message.
//! It is the two frames of a ZeroMQ stream message laid end to end, so the
//! gateway passes payloads through without decoding them.

/// The topic and the payload: `str(topic) ++ payload`.
pub fn wrap(topic: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(topic.len() + payload.len() + 2);
    // Topics are short words: a fixstr (up to 31 bytes) or a str 8.
    if topic.len() < 32 {
        out.push(0xa0 | topic.len() as u8);
    } else {
        out.push(0xd9);
        out.push(topic.len().min(255) as u8);
    }
    out.extend_from_slice(&topic[..topic.len().min(255)]);
    out.extend_from_slice(payload);
    out
}

/// Why an inbound message is not an envelope.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
pub enum Unwrap {
    #[error("a message starts with its topic, a MessagePack string")]
    NoTopic,
    #[error("the topic is not UTF-8")]
    NotUtf8,
}

/// Splits `str(topic) ++ payload`; the payload is the protocol decoder's
/// to check.
pub fn unwrap(message: &[u8]) -> Result<(&str, &[u8]), Unwrap> {
    let (&first, rest) = message.split_first().ok_or(Unwrap::NoTopic)?;
    let (len, rest) = match first {
        0xa0..=0xbf => (usize::from(first & 0x1f), rest),
        0xd9 => {
            let (&len, rest) = rest.split_first().ok_or(Unwrap::NoTopic)?;
            (usize::from(len), rest)
        }
        _ => return Err(Unwrap::NoTopic),
    };
    if rest.len() < len {
        return Err(Unwrap::NoTopic);
    }
    let (topic, payload) = rest.split_at(len);
    let topic = std::str::from_utf8(topic).map_err(|_| Unwrap::NotUtf8)?;
    Ok((topic, payload))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_envelope_reads_back_and_is_two_msgpack_values() {
        let payload =
            rmp_serde::to_vec_named(&std::collections::BTreeMap::from([("v", 2)])).unwrap();
        for topic in ["status", "a_topic_longer_than_thirty_one_bytes"] {
            let m = wrap(topic.as_bytes(), &payload);
            assert_eq!(unwrap(&m), Ok((topic, &payload[..])));
            let mut reader = &m[..];
            let t: String = rmp_serde::decode::from_read(&mut reader).unwrap();
            assert_eq!(t, topic);
            assert_eq!(reader, &payload[..]);
        }
        for bad in [&[][..], &[0x92, 0x01][..], &[0xa5, b'a'][..], &[0xd9][..]] {
            assert_eq!(unwrap(bad), Err(Unwrap::NoTopic), "{bad:?}");
        }
        assert_eq!(unwrap(&[0xa1, 0xff]), Err(Unwrap::NotUtf8));
    }
}
