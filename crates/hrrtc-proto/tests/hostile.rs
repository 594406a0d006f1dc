//! Frames that are broken, hostile or just wrong: each must be refused with
//! the error the daemon counts it under, and none may panic. The daemon must
//! answer every control request, so every refused request must also yield an
//! error reply that encodes.

mod common;

use common::*;
use hrrtc_proto::validate::{MAX_DELTA_EDGES, MAX_DELTA_NODES, MAX_PATH_WAYPOINTS, MAX_TEXT_BYTES};
use hrrtc_proto::*;
use serde_json::{json, Value};

/// Decodes `bytes` as every message type and as a request, and checks that a
/// refused request still gets an encodable reply with the same id.
fn decode_all(bytes: &[u8]) -> Vec<Result<(), DecodeError>> {
    let rejection = decode_request(bytes).err();
    if let Some(r) = &rejection {
        let reply = r.reply();
        let encoded = encode(&reply).unwrap_or_else(|e| panic!("the reply to {bytes:02x?}: {e}"));
        let back: Reply = decode(&encoded).unwrap();
        assert_eq!(back, reply);
        assert_eq!(back.id, r.id);
    }
    vec![
        decode::<DeviceState>(bytes).map(drop),
        decode::<Feedback>(bytes).map(drop),
        decode::<Status>(bytes).map(drop),
        decode::<RoadmapDelta>(bytes).map(drop),
        decode::<Path>(bytes).map(drop),
        decode::<Request>(bytes).map(drop),
        decode::<Reply>(bytes).map(drop),
        rejection.map_or(Ok(()), |r| Err(r.cause)),
    ]
}

fn device_json() -> Value {
    wire_json(&device_state_contact())
}

fn device_with(pointer: &str, value: Value) -> Vec<u8> {
    let mut v = device_json();
    *v.pointer_mut(pointer).unwrap() = value;
    pack(&v)
}

fn invalid_field(result: Result<DeviceState, DecodeError>) -> (String, Problem) {
    match result {
        Err(DecodeError::Invalid { source, .. }) => (source.field, source.problem),
        other => panic!("expected an invalid device state, got {other:?}"),
    }
}

#[test]
fn thousands_of_random_byte_strings_are_refused_without_panicking() {
    let mut rng = Rng::new(0x5eed);
    for i in 0..4000 {
        let len = rng.below(if i % 10 == 0 { 4000 } else { 200 });
        let mut input = bytes(&mut rng, len);
        // Half of them start like a map, to get past the first byte.
        if i % 2 == 0 && !input.is_empty() {
            input[0] = 0x80 | (input[0] & 0x0f);
        }
        for r in decode_all(&input) {
            assert!(
                matches!(
                    r,
                    Err(DecodeError::Undecodable { .. } | DecodeError::BadVersion { .. })
                ),
                "{input:02x?}: {r:?}"
            );
        }
        let topic_len = rng.below(12);
        let topic = bytes(&mut rng, topic_len);
        let frames = [topic.as_slice(), input.as_slice()];
        assert!(decode_event(&frames).is_err());
        assert!(decode_stream::<DeviceState, _>(&frames).is_err());
    }
}

/// A random MessagePack value that is well formed but means nothing, with the
/// keys the decoder looks at showing up often.
fn random_value(rng: &mut Rng, depth: u32) -> Value {
    const KEYS: [&str; 12] = [
        "v",
        "id",
        "cmd",
        "seq",
        "pose",
        "position",
        "orientation",
        "force",
        "ok",
        "result",
        "alpha",
        "frame_id",
    ];
    match rng.below(if depth > 4 { 6 } else { 8 }) {
        0 => Value::Null,
        1 => json!(rng.below(3) == 0),
        2 => json!(rng.below(5)),
        3 => json!(-(rng.below(1000) as i64)),
        4 => json!((rng.next_u64() as f64 / u64::MAX as f64 - 0.5) * 4.0),
        5 => json!(["scene", "start", "hello", "set_params", "x"][rng.below(5)]),
        6 => Value::Array(
            (0..rng.below(5))
                .map(|_| random_value(rng, depth + 1))
                .collect(),
        ),
        _ => Value::Object(
            (0..rng.below(6))
                .map(|_| {
                    let key = KEYS[rng.below(KEYS.len())].to_string();
                    (key, random_value(rng, depth + 1))
                })
                .collect(),
        ),
    }
}

#[test]
fn thousands_of_random_well_formed_maps_are_refused_without_panicking() {
    let mut rng = Rng::new(7);
    for _ in 0..3000 {
        let mut value = Value::Object(Default::default());
        for _ in 0..rng.below(6) {
            if let (Value::Object(m), Value::Object(extra)) =
                (&mut value, random_value(&mut rng, 1))
            {
                m.extend(extra);
            }
        }
        if rng.below(2) == 0 {
            value["v"] = json!(1);
        }
        let bytes = pack(&value);
        for r in decode_all(&bytes) {
            assert!(r.is_err(), "{value} decoded");
        }
    }
}

#[test]
fn every_truncation_of_every_fixture_is_undecodable() {
    for (name, msg) in canonical() {
        let bytes = msg.encoded();
        for cut in 0..bytes.len() {
            for r in decode_all(&bytes[..cut]) {
                assert!(
                    matches!(r, Err(DecodeError::Undecodable { .. })),
                    "{name} cut at {cut}: {r:?}"
                );
            }
            let rejection = decode_request(&bytes[..cut]).unwrap_err();
            assert_eq!(
                (rejection.id, rejection.code),
                (None, ErrorCode::BadRequest)
            );
        }
    }
}

#[test]
fn every_single_byte_change_of_every_fixture_decodes_or_is_refused_without_panicking() {
    let (mut refused, mut total) = (0, 0);
    for (_, msg) in canonical() {
        let bytes = msg.encoded();
        for i in 0..bytes.len() {
            for replacement in [0x00, 0xc1, 0xff, bytes[i] ^ 0x01, bytes[i] ^ 0x80] {
                let mut changed = bytes.clone();
                changed[i] = replacement;
                // What decodes has passed validation; what is refused is
                // refused with an error, never a panic, and a refused
                // request still gets its reply.
                if let Err(r) = decode_request(&changed) {
                    assert!(encode(&r.reply()).is_ok());
                }
                refused += usize::from(msg.decode_as_own_type(&changed).is_err());
                total += 1;
            }
        }
    }
    // Most changes break the frame: the check above is not vacuous. (A
    // byte changed inside a number mostly gives another valid number, and
    // the mesh chunk is mostly numbers.)
    assert!(refused * 2 > total, "{refused} of {total} refused");
}

#[test]
fn bytes_after_the_map_make_the_frame_undecodable() {
    let mut bytes = encode(&device_state_contact()).unwrap();
    bytes.push(0xc0);
    assert!(matches!(
        decode::<DeviceState>(&bytes),
        Err(DecodeError::Undecodable { reason, .. }) if reason.contains("1 bytes after")
    ));
}

#[test]
fn an_oversized_frame_is_refused_before_it_is_read() {
    // A valid device state padded with an unknown key up to the limit and
    // one byte beyond.
    let mut v = device_json();
    v["padding"] = json!("");
    let base = pack(&v).len();
    let pad = |n: usize| {
        let mut v = device_json();
        v["padding"] = json!("x".repeat(n));
        pack(&v)
    };
    // Strings of 65 536 bytes and more take a 5-byte header instead of 3.
    let at_limit = pad(MAX_FRAME_BYTES - base - 2);
    assert_eq!(at_limit.len(), MAX_FRAME_BYTES);
    assert_eq!(decode::<DeviceState>(&at_limit), Ok(device_state_contact()));
    let over = [at_limit.as_slice(), &[0]].concat();
    assert_eq!(
        decode::<DeviceState>(&over),
        Err(DecodeError::Oversized {
            len: MAX_FRAME_BYTES + 1,
            max: MAX_FRAME_BYTES
        })
    );
    let garbage = vec![0xff; 10 * MAX_FRAME_BYTES];
    assert!(matches!(
        decode_request(&garbage),
        Err(Rejection {
            id: None,
            code: ErrorCode::BadRequest,
            cause: DecodeError::Oversized { .. }
        })
    ));
}

#[test]
fn values_of_the_wrong_type_are_undecodable() {
    for (pointer, value) in [
        ("/seq", json!("48213")),
        ("/seq", json!(48213.0)),
        ("/seq", json!(-1)),
        ("/t", json!("now")),
        ("/force", json!([1.0, 2.0])),
        ("/force", json!([1.0, 2.0, 3.0, 4.0])),
        ("/pose", json!("identity")),
        ("/pose/orientation", json!({"x": 0, "y": 0, "z": 0, "w": 1})),
        ("/contact", json!(true)),
        ("/frame_id", json!(7)),
    ] {
        let r = decode::<DeviceState>(&device_with(pointer, value.clone()));
        assert!(
            matches!(
                r,
                Err(DecodeError::Undecodable {
                    kind: "device state",
                    ..
                })
            ),
            "{pointer} = {value}: {r:?}"
        );
    }
    let mut feedback = wire_json(&feedback_contact());
    feedback["mode"] = json!("flying");
    assert!(matches!(
        decode::<Feedback>(&pack(&feedback)),
        Err(DecodeError::Undecodable { reason, .. }) if reason.contains("flying")
    ));
}

#[test]
fn a_missing_field_is_undecodable_and_a_missing_optional_one_is_none() {
    let mut v = device_json();
    v.as_object_mut().unwrap().remove("handle");
    assert!(matches!(
        decode::<DeviceState>(&pack(&v)),
        Err(DecodeError::Undecodable { reason, .. }) if reason.contains("handle")
    ));
    let mut v = device_json();
    v.as_object_mut().unwrap().remove("contact");
    assert_eq!(decode::<DeviceState>(&pack(&v)).unwrap().contact, None);
    let v = device_with("/contact", Value::Null);
    assert_eq!(decode::<DeviceState>(&v).unwrap().contact, None);
}

#[test]
fn what_other_languages_naturally_send_decodes() {
    // Integers where reals are expected, as Python's `[0, 0, 0]`, and keys
    // this version does not know.
    let mut v = device_json();
    v["torque"] = json!([0, 0, 0]);
    v["t"] = json!(193);
    v["vendor_extra"] = json!({"buttons": [true, false]});
    let s = decode::<DeviceState>(&pack(&v)).unwrap();
    assert_eq!((s.torque, s.t), ([0.0; 3], 193.0));

    // Single-precision reals, as Unity's `float`.
    #[derive(serde::Serialize)]
    struct Pose32 {
        position: [f32; 3],
        orientation: [f32; 4],
    }
    #[derive(serde::Serialize)]
    struct Frame {
        #[serde(flatten)]
        rest: serde_json::Map<String, Value>,
        pose: Pose32,
    }
    let q = TURNED.map(|c| c as f32);
    let mut rest = device_json().as_object().unwrap().clone();
    rest.remove("pose");
    let frame = rmp_serde::to_vec_named(&Frame {
        rest,
        pose: Pose32 {
            position: [-0.075, 0.05, 0.06],
            orientation: q,
        },
    })
    .unwrap();
    let w32 = [&[0xca][..], &q[3].to_be_bytes()].concat();
    assert!(
        frame.windows(5).any(|w| w == w32),
        "no float32 in the frame"
    );
    let s = decode::<DeviceState>(&frame).unwrap();
    assert_eq!(s.pose.orientation, q.map(f64::from));
}

/// A field's path and a way to spoil that field.
type Spoil = (&'static str, fn(&mut DeviceState));

#[test]
fn nan_and_infinity_are_invalid_wherever_they_are() {
    let cases: [Spoil; 8] = [
        ("t", |s| s.t = f64::NAN),
        ("pose.position", |s| s.pose.position[1] = f64::INFINITY),
        ("pose.orientation", |s| s.pose.orientation[3] = f64::NAN),
        ("handle.position", |s| {
            s.handle.position[0] = f64::NEG_INFINITY
        }),
        ("force", |s| s.force[2] = f64::NAN),
        ("torque", |s| s.torque[0] = f64::INFINITY),
        ("contact.depth", |s| {
            s.contact.as_mut().unwrap().depth = f64::NAN
        }),
        ("delta_p", |s| s.delta_p = Some([0.0, f64::NAN, 0.0])),
    ];
    for (field, spoil) in cases {
        let mut s = device_state_contact();
        spoil(&mut s);
        let (f, problem) = invalid_field(decode(&raw(PROTOCOL_VERSION, &s)));
        assert_eq!((f.as_str(), problem), (field, Problem::NotFinite));
        assert!(
            matches!(encode(&s), Err(EncodeError::Invalid { .. })),
            "{field}"
        );
    }
}

#[test]
fn a_quaternion_must_be_unit_within_the_documented_tolerance() {
    use hrrtc_proto::validate::QUATERNION_NORM_TOLERANCE as TOL;
    let scaled = |k: f64| {
        let mut s = device_state_contact();
        s.pose.orientation = TURNED.map(|c| c * k);
        decode::<DeviceState>(&raw(PROTOCOL_VERSION, &s))
    };
    assert!(scaled(1.0 + 0.9 * TOL).is_ok());
    assert!(scaled(1.0 - 0.9 * TOL).is_ok());
    for k in [1.0 + 1.1 * TOL, 1.0 - 1.1 * TOL, 0.0, 2.0] {
        let (field, problem) = invalid_field(scaled(k));
        assert_eq!(field, "pose.orientation");
        assert!(
            matches!(problem, Problem::NotUnit { .. }),
            "{k}: {problem:?}"
        );
    }
    let mut s = device_state_contact();
    s.contact.as_mut().unwrap().normal = [-2.0, 0.0, 0.0];
    assert_eq!(
        invalid_field(decode(&raw(PROTOCOL_VERSION, &s))).0,
        "contact.normal"
    );
}

#[test]
fn magnitudes_beyond_the_sanity_bounds_are_invalid() {
    use hrrtc_proto::validate::{MAX_COORDINATE_M, MAX_FORCE_N, MAX_TORQUE_NM};
    let cases: [Spoil; 4] = [
        ("force", |s| s.force = [MAX_FORCE_N, 1.0, 0.0]),
        ("torque", |s| s.torque = [0.0, 0.0, -1.01 * MAX_TORQUE_NM]),
        ("pose.position", |s| {
            s.pose.position = [MAX_COORDINATE_M, 0.0, 1.0]
        }),
        ("delta_p", |s| s.delta_p = Some([0.0, 1e300, 1e300])),
    ];
    for (field, spoil) in cases {
        let mut s = device_state_contact();
        spoil(&mut s);
        let (f, problem) = invalid_field(decode(&raw(PROTOCOL_VERSION, &s)));
        assert_eq!(f, field);
        assert!(
            matches!(problem, Problem::TooLarge { .. }),
            "{field}: {problem:?}"
        );
    }
    let mut s = device_state_contact();
    s.force = [0.99 * MAX_FORCE_N, 0.0, 0.0];
    assert!(decode::<DeviceState>(&raw(PROTOCOL_VERSION, &s)).is_ok());
    s.contact.as_mut().unwrap().depth = -0.001;
    let (f, problem) = invalid_field(decode(&raw(PROTOCOL_VERSION, &s)));
    assert_eq!(f, "contact.depth");
    assert!(matches!(problem, Problem::OutOfRange { .. }));
}

#[test]
fn a_device_state_in_another_frame_is_invalid() {
    let (f, problem) = invalid_field(decode(&device_with("/frame_id", json!("unity"))));
    assert_eq!(f, "frame_id");
    assert_eq!(
        problem,
        Problem::UnknownFrame {
            found: "unity".into()
        }
    );
}

#[test]
fn a_wrong_missing_or_mistyped_version_is_bad_version() {
    let mut v = device_json();
    for (version, found) in [
        (json!(1), Some(1)),
        (json!(3), Some(3)),
        (json!(0), Some(0)),
        (json!(65537), Some(65537)),
        (json!(-1), None),
        (json!("2"), None),
        (json!(2.0), None),
        (Value::Null, None),
    ] {
        v["v"] = version.clone();
        assert_eq!(
            decode::<DeviceState>(&pack(&v)),
            Err(DecodeError::BadVersion { found }),
            "v = {version}"
        );
    }
    v.as_object_mut().unwrap().remove("v");
    assert_eq!(
        decode::<DeviceState>(&pack(&v)),
        Err(DecodeError::BadVersion { found: None })
    );
    // A message of another version may look like anything: the version is
    // judged before the fields.
    assert_eq!(
        decode::<DeviceState>(&pack(&json!({"v": 3, "state": [1, 2, 3]}))),
        Err(DecodeError::BadVersion { found: Some(3) })
    );
}

#[test]
fn deep_nesting_is_undecodable_and_does_not_overflow_the_stack() {
    let mut deep = vec![0x91; MAX_FRAME_BYTES - 1];
    deep.push(0x01);
    let mut in_a_map = vec![0x82, 0xa1, b'v', 0x01, 0xa1, b'x'];
    in_a_map.extend(std::iter::repeat_n(0x81, 20_000).flat_map(|m| [m, 0xa1, b'k']));
    in_a_map.push(0xc0);
    for bytes in [deep, in_a_map] {
        for r in decode_all(&bytes) {
            assert!(matches!(r, Err(DecodeError::Undecodable { .. })), "{r:?}");
        }
    }
}

#[test]
fn lengths_that_claim_more_than_the_frame_holds_are_undecodable() {
    for header in [
        &[0xdd, 0xff, 0xff, 0xff, 0xff][..], // array32 of 4 294 967 295 elements
        &[0xdf, 0xff, 0xff, 0xff, 0xff][..], // map32
        &[0xdb, 0xff, 0xff, 0xff, 0xff][..], // str32
        &[0xc6, 0xff, 0xff, 0xff, 0xff][..], // bin32
        &[0xc9, 0xff, 0xff, 0xff, 0xff, 0x01][..], // ext32
    ] {
        // At the top, and as the value of a field.
        let mut nested = vec![0x82, 0xa1, b'v', 0x01, 0xa3, b's', b'e', b'q'];
        nested.extend_from_slice(header);
        for bytes in [header.to_vec(), nested] {
            for r in decode_all(&bytes) {
                assert!(
                    matches!(r, Err(DecodeError::Undecodable { .. })),
                    "{bytes:02x?}: {r:?}"
                );
            }
        }
    }
}

#[test]
fn a_duplicate_key_is_undecodable() {
    let mut bytes = encode(&request(1, Command::Start)).unwrap();
    bytes[0] += 1; // one more entry...
    bytes.extend_from_slice(&[0xa3, b'c', b'm', b'd', 0xa8]); // ...a second "cmd"
    bytes.extend_from_slice(b"shutdown");
    let rejection = decode_request(&bytes).unwrap_err();
    assert_eq!(rejection.code, ErrorCode::BadRequest);
    assert!(
        rejection.to_string().contains("duplicate key \"cmd\""),
        "{rejection}"
    );
}

#[test]
fn invalid_utf8_in_a_string_is_undecodable() {
    let mut bytes = encode(&device_state_contact()).unwrap();
    let at = bytes.windows(5).position(|w| w == b"scene").unwrap();
    bytes[at] = 0xff;
    assert!(matches!(
        decode::<DeviceState>(&bytes),
        Err(DecodeError::Undecodable { .. })
    ));
}

#[test]
fn a_top_level_array_is_undecodable_even_with_the_right_fields_in_order() {
    let s = device_state_contact();
    let as_array = rmp_serde::to_vec(&(
        1u16,
        &s.frame_id,
        s.seq,
        s.t,
        s.pose,
        s.handle,
        s.force,
        s.torque,
        s.contact,
        s.delta_p,
    ))
    .unwrap();
    assert!(matches!(
        decode::<DeviceState>(&as_array),
        Err(DecodeError::Undecodable { .. })
    ));
}

fn rejected(value: Value) -> Rejection {
    decode_request(&pack(&value)).unwrap_err()
}

#[test]
fn every_broken_request_gets_the_error_code_that_says_why() {
    let cases = [
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "launch"}),
            Some(3),
            ErrorCode::UnknownCommand,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": 7}),
            Some(3),
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3}),
            Some(3),
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "cmd": "start"}),
            None,
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": "3", "cmd": "start"}),
            None,
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": -3, "cmd": "start"}),
            None,
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": 1, "id": 3, "cmd": "start"}),
            Some(3),
            ErrorCode::BadVersion,
        ),
        (
            json!({"id": 3, "cmd": "start"}),
            Some(3),
            ErrorCode::BadVersion,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "alpah": 0.5}),
            Some(3),
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "start", "now": true}),
            Some(3),
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "alpha": "high"}),
            Some(3),
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "shooter": "laser"}),
            Some(3),
            ErrorCode::InvalidParam,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "shooter": "HRRTC"}),
            Some(3),
            ErrorCode::InvalidParam,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "shooter": 1}),
            Some(3),
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "hello"}),
            Some(3),
            ErrorCode::BadRequest,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "alpha": 1.5}),
            Some(3),
            ErrorCode::InvalidParam,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "ellipse_gain": 0.0}),
            Some(3),
            ErrorCode::InvalidParam,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "ellipse_min_area": 0.2, "ellipse_max_area": 0.1}),
            Some(3),
            ErrorCode::InvalidParam,
        ),
        (
            json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "load_scene", "path": ""}),
            Some(3),
            ErrorCode::InvalidParam,
        ),
        (json!([1, 3, "start"]), None, ErrorCode::BadRequest),
        (json!("start"), None, ErrorCode::BadRequest),
    ];
    for (value, id, code) in cases {
        let r = rejected(value.clone());
        assert_eq!((r.id, r.code), (id, code), "{value}: {r}");
        let reply = r.reply();
        assert_eq!(reply.id, id);
        assert!(matches!(&reply.outcome, Err(e) if e.code == code));
        let back: Reply = decode(&encode(&reply).unwrap()).unwrap();
        assert_eq!(back, reply);
    }
}

#[test]
fn a_huge_unknown_command_or_key_still_gets_a_short_reply() {
    let huge = "k".repeat(30_000);
    for value in [
        json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": huge}),
        json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "start", huge.as_str(): 1}),
        json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "hello", "client": 7, "x": huge}),
    ] {
        let reply = rejected(value).reply();
        let Err(e) = &reply.outcome else { panic!() };
        assert!(e.message.len() < MAX_TEXT_BYTES, "{}", e.message.len());
        assert!(encode(&reply).is_ok());
    }
}

#[test]
fn set_params_accepts_any_subset_and_nil_means_unchanged() {
    let r = decode_request(&pack(
        &json!({"v": PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "seed": 9, "alpha": null}),
    ))
    .unwrap();
    assert_eq!(
        r.command,
        Command::SetParams(Params {
            seed: Some(9),
            ..Params::default()
        })
    );
    // Integers where reals are expected, as a Python client writes them.
    let r = decode_request(&pack(
        &json!({"v": PROTOCOL_VERSION, "id": 4, "cmd": "set_params", "alpha": 1, "ellipse_min_area": 0}),
    ))
    .unwrap();
    assert_eq!(
        r.command,
        Command::SetParams(Params {
            alpha: Some(1.0),
            ellipse_min_area: Some(0.0),
            ..Params::default()
        })
    );
}

#[test]
fn stream_frames_must_be_a_known_topic_and_a_payload() {
    let [topic, payload] = encode_stream(&device_state_contact()).unwrap();
    assert_eq!(topic, b"device");
    assert_eq!(
        decode_stream::<DeviceState, _>(&[&topic, &payload]),
        Ok(device_state_contact())
    );
    assert_eq!(
        decode_event(&[&topic, &payload]),
        Ok(Event::Device(device_state_contact()))
    );
    for frames in [
        vec![],
        vec![payload.clone()],
        vec![topic.clone(), payload.clone(), payload.clone()],
    ] {
        assert!(matches!(
            decode_stream::<DeviceState, _>(&frames),
            Err(DecodeError::Undecodable {
                kind: "multipart message",
                ..
            })
        ));
    }
    for wrong in [&b"devices"[..], b"Device", b"", b"status", b"\xff\xfe"] {
        assert!(
            matches!(
                decode_stream::<DeviceState, _>(&[wrong, &payload]),
                Err(DecodeError::UnknownTopic { .. })
            ),
            "{wrong:?}"
        );
    }
    // A known topic with the wrong message behind it.
    assert!(matches!(
        decode_event(&[&b"status"[..], &payload]),
        Err(DecodeError::Undecodable { kind: "status", .. })
    ));
    let [t, p] = encode_stream(&status()).unwrap();
    assert_eq!(decode_event(&[t, p]), Ok(Event::Status(status())));
}

#[test]
fn the_encoder_refuses_what_the_decoder_would() {
    let mut f = feedback_contact();
    f.force[0] = f64::NAN;
    assert!(matches!(
        encode(&f),
        Err(EncodeError::Invalid {
            kind: "feedback",
            ..
        })
    ));
    let mut f = feedback_contact();
    f.ellipse.as_mut().unwrap().major_axis = [-1.0, 0.0, 0.0];
    assert!(
        matches!(encode(&f), Err(EncodeError::Invalid { source, .. }) if source.field == "ellipse.major_axis")
    );
    let mut f = feedback_contact();
    f.ellipse.as_mut().unwrap().semi_minor = 0.05;
    assert!(
        matches!(encode(&f), Err(EncodeError::Invalid { source, .. }) if source.field == "ellipse.semi_minor")
    );

    let mut d = roadmap_delta();
    d.edges.push([1_872, 1_873]);
    assert!(matches!(
        encode(&d),
        Err(EncodeError::Invalid { source, .. }) if source.problem == Problem::NoSuchNode { index: 1_873, limit: 1_873 }
    ));
    let mut d = roadmap_delta();
    d.edges.push([5, 5]);
    assert!(
        matches!(encode(&d), Err(EncodeError::Invalid { source, .. }) if source.problem == Problem::SelfLoop)
    );
    let mut d = roadmap_delta();
    d.nodes = vec![Pose::IDENTITY; MAX_DELTA_NODES + 1];
    assert!(
        matches!(encode(&d), Err(EncodeError::Invalid { source, .. }) if source.field == "nodes")
    );
    // The node count saturates instead of overflowing.
    let d = RoadmapDelta {
        first_node: u64::MAX,
        nodes: vec![Pose::IDENTITY; 2],
        edges: vec![[u64::MAX - 1, 0]],
        ..RoadmapDelta::default()
    };
    assert!(encode(&d).is_ok());
    let d = RoadmapDelta {
        first_node: u64::MAX,
        nodes: vec![Pose::IDENTITY],
        edges: vec![[u64::MAX, 0]],
        ..RoadmapDelta::default()
    };
    assert!(matches!(
        encode(&d),
        Err(EncodeError::Invalid { source, .. }) if source.problem == Problem::NoSuchNode { index: u64::MAX, limit: u64::MAX }
    ));

    let mut p = path();
    p.waypoints.clear();
    assert!(
        matches!(encode(&p), Err(EncodeError::Invalid { source, .. }) if source.problem == Problem::Empty)
    );
    let mut st = status();
    st.alpha = 1.5;
    assert!(
        matches!(encode(&Reply::ok(1, Response::GetStatus(Box::new(st)))), Err(EncodeError::Invalid { source, .. }) if source.field == "result.alpha")
    );
}

#[test]
fn the_largest_messages_hrrtc_may_send_fit_the_frame_limit() {
    let far = Pose::new([-577.0, 577.0, -577.0], [0.5, -0.5, 0.5, -0.5]);
    let first = u64::MAX - MAX_DELTA_NODES as u64;
    let delta = RoadmapDelta {
        seq: u64::MAX,
        generation: u64::MAX,
        first_node: first,
        first_edge: Some(u64::MAX - MAX_DELTA_EDGES as u64),
        nodes: vec![far; MAX_DELTA_NODES],
        edges: (0..MAX_DELTA_EDGES as u64)
            .map(|i| [first + i % 256, first + (i + 1) % 256])
            .collect(),
        sources: vec![WaypointSource::Operator; MAX_DELTA_NODES],
    };
    // The largest page of `get_roadmap`: a full delta's content, with the
    // largest numbers.
    let page = RoadmapPage {
        generation: u64::MAX,
        delta_seq: Some(u64::MAX),
        nodes_total: u64::MAX,
        edges_total: u64::MAX,
        first_node: delta.first_node,
        first_edge: delta.first_edge.unwrap_or(0),
        nodes: delta.nodes.clone(),
        sources: delta.sources.clone(),
        edges: delta.edges.clone(),
    };
    // A chunk of triangles that share no vertex, at the largest
    // coordinates, with the largest obstacle names in a page of them.
    let chunk = MeshChunk {
        mesh: u64::MAX,
        chunk: u64::MAX - 1,
        chunks: u64::MAX,
        positions: vec![-999.999_9_f32; 9 * MESH_CHUNK_TRIANGLES],
        indices: (0..3 * MESH_CHUNK_TRIANGLES as u32).collect(),
    };
    let long = "é".repeat(MAX_TEXT_BYTES / 2);
    let mut st = status();
    st.scene = Some(long.clone());
    let path = Path {
        waypoints: vec![far; MAX_PATH_WAYPOINTS],
        length: 1e9,
        time_s: 1e9,
        sources: vec![WaypointSource::Shortcut; MAX_PATH_WAYPOINTS],
    };
    let sizes = [
        encode(&delta).unwrap().len(),
        encode(&Reply::ok(u64::MAX, Response::GetRoadmap(Box::new(page))))
            .unwrap()
            .len(),
        encode(&Reply::ok(u64::MAX, Response::GetPath(path.clone())))
            .unwrap()
            .len(),
        encode(&path).unwrap().len(),
        encode(&Reply::ok(u64::MAX, Response::GetMesh(chunk)))
            .unwrap()
            .len(),
        encode(&Reply::ok(u64::MAX, Response::GetStatus(Box::new(st))))
            .unwrap()
            .len(),
        encode(&Reply::error(
            Some(u64::MAX),
            ErrorCode::Internal,
            long.clone(),
        ))
        .unwrap()
        .len(),
        encode(&request(u64::MAX, Command::LoadScene { path: long }))
            .unwrap()
            .len(),
    ];
    for len in sizes {
        assert!(len <= MAX_FRAME_BYTES, "{sizes:?}");
    }
    // A device state is small enough for the high rates.
    assert!(encode(&device_state_contact()).unwrap().len() < 512);
}

#[test]
fn a_reply_with_ok_and_error_that_disagree_is_undecodable() {
    for value in [
        json!({"v": PROTOCOL_VERSION, "id": 1, "ok": true, "cmd": "start", "error": null, "result": null}),
        json!({"v": PROTOCOL_VERSION, "id": 1, "ok": false, "cmd": null, "error": null, "result": null}),
        json!({"v": PROTOCOL_VERSION, "id": 1, "ok": true, "cmd": null, "error": null, "result": {}}),
        json!({"v": PROTOCOL_VERSION, "id": 1, "ok": true, "cmd": "launch", "error": null, "result": {}}),
        json!({"v": PROTOCOL_VERSION, "id": 1, "ok": true, "cmd": "get_status", "error": null, "result": {}}),
    ] {
        assert!(
            matches!(
                decode::<Reply>(&pack(&value)),
                Err(DecodeError::Undecodable { kind: "reply", .. })
            ),
            "{value}"
        );
    }
}
