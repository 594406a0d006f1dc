//! Rules of `proto/PROTOCOL.md` that a client author relies on, checked
//! against the code and the golden fixtures: the nesting limit as the
//! document counts it, the sequence number of a refused state, the ellipse's
//! angle convention and the path's documented length.

mod common;

use common::*;
use hrrtc_proto::codec::MAX_NESTING;
use hrrtc_proto::*;
use serde_json::{json, Value};

/// A device state with an unknown key whose value nests so that the whole
/// message nests `levels` deep (its own map is level 1).
fn nested_device_state(levels: usize) -> Vec<u8> {
    let mut inner = json!(0);
    for _ in 0..levels - 1 {
        inner = json!([inner]);
    }
    let mut v = wire_json(&device_state_contact());
    v["extra"] = inner;
    pack(&v)
}

#[test]
fn nesting_is_accepted_to_the_documented_depth_and_refused_one_beyond() {
    assert_eq!(MAX_NESTING, 16, "PROTOCOL.md section 2 says 16");
    // levels - 1 arrays around a scalar, inside the message's map.
    assert_eq!(
        decode::<DeviceState>(&nested_device_state(MAX_NESTING)),
        Ok(device_state_contact())
    );
    assert!(matches!(
        decode::<DeviceState>(&nested_device_state(MAX_NESTING + 1)),
        Err(DecodeError::Undecodable { .. })
    ));
}

#[test]
fn a_refused_state_still_shows_its_seq() {
    let mut v = wire_json(&device_state_contact());
    v["force"] = json!([1e9, 0.0, 0.0]);
    let bytes = pack(&v);
    assert!(matches!(
        decode::<DeviceState>(&bytes),
        Err(DecodeError::Invalid { .. })
    ));
    assert_eq!(peek_seq(&bytes), Some(48_213));
    assert_eq!(peek_seq(&[0x93, 0x01, 0x02, 0x03]), None);
}

fn golden(name: &str) -> Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../proto/fixtures")
        .join(format!("{name}.json"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn vec3(v: &Value) -> [f64; 3] {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    [a[0], a[1], a[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[test]
fn the_feedback_fixture_draws_its_ellipse_by_the_documented_convention() {
    let e = &golden("feedback")["ellipse"];
    let (n, t, a) = (
        vec3(&e["normal"]),
        vec3(&e["tangent"]),
        vec3(&e["major_axis"]),
    );
    let theta = e["theta"].as_f64().unwrap();
    let b = cross(n, t);
    for i in 0..3 {
        let drawn = theta.cos() * t[i] + theta.sin() * b[i];
        assert!(
            (drawn - a[i]).abs() < 1e-12,
            "axis {i}: {drawn} vs {}",
            a[i]
        );
    }
    // t_c is the Gram–Schmidt of y (x is within 0.9 of n) against n.
    assert_eq!(t, [0.0, 1.0, 0.0]);
    let ratio = e["semi_major"].as_f64().unwrap() / e["semi_minor"].as_f64().unwrap();
    assert!((ratio - (4.0 * e["phi"].as_f64().unwrap()).exp()).abs() < 1e-12);
}

#[test]
fn the_path_fixtures_length_is_its_waypoints_by_the_documented_metric() {
    // Computed apart from the crate, from the golden file's waypoints:
    // 0.579137 + 0.24 + 0.27 m of translation and a quarter turn at the
    // cube's radius √3 · 0.05 m.
    let expected = 1.225_172_241_740_376_8;
    for p in [golden("path"), golden("reply_get_path")["result"].clone()] {
        let path: Path = serde_json::from_value(p).unwrap();
        assert!((path.length - expected).abs() < 1e-9, "{}", path.length);
        let length = metric_length(&path.waypoints, PATH_PART_RADIUS);
        assert!((length - expected).abs() < 1e-9, "{length}");
    }
}
