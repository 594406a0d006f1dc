//! The golden fixtures in `proto/fixtures/`: for every message, the exact
//! bytes hrrtc sends (`<name>.msgpack`) and the same message as JSON
//! (`<name>.json`), for implementations in other languages to test against.
//!
//! After a deliberate change to the protocol, rewrite them with
//! `HRRTC_BLESS=1 cargo test -p hrrtc-proto --test fixtures`, and review the
//! diff: it is a change of the wire format.

mod common;

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::Once;

use common::canonical;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../proto/fixtures")
}

fn read(name: &str, ext: &str) -> Vec<u8> {
    let path = dir().join(format!("{name}.{ext}"));
    std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (write the fixtures with HRRTC_BLESS=1 cargo test -p hrrtc-proto --test fixtures)",
            path.display()
        )
    })
}

/// Writes every fixture when `HRRTC_BLESS=1`, once, before any test reads them.
fn bless_if_asked() {
    static BLESS: Once = Once::new();
    BLESS.call_once(|| {
        if std::env::var_os("HRRTC_BLESS").is_some_and(|v| v == "1") {
            std::fs::create_dir_all(dir()).unwrap();
            for (name, msg) in canonical() {
                std::fs::write(dir().join(format!("{name}.msgpack")), msg.encoded()).unwrap();
                std::fs::write(dir().join(format!("{name}.json")), msg.pretty_json()).unwrap();
            }
        }
    });
}

/// Runs `check` on every fixture and reports all failures at once.
fn each_fixture(check: impl Fn(&str, &dyn common::Golden) -> Result<(), String>) {
    bless_if_asked();
    let failures: Vec<String> = canonical()
        .iter()
        .filter_map(|(name, msg)| {
            check(name, msg.as_ref())
                .err()
                .map(|e| format!("{name}: {e}"))
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn encoding_each_canonical_message_gives_exactly_its_golden_bytes() {
    each_fixture(|name, msg| {
        let golden = read(name, "msgpack");
        let ours = msg.encoded();
        if ours == golden {
            Ok(())
        } else {
            Err(format!("encodes to {ours:02x?}\n  golden   {golden:02x?}"))
        }
    });
}

#[test]
fn decoding_each_golden_file_gives_its_canonical_message() {
    each_fixture(|name, msg| msg.decodes_to_self(&read(name, "msgpack")));
}

#[test]
fn each_json_twin_is_the_canonical_message_as_json() {
    each_fixture(|name, msg| {
        let twin: serde_json::Value =
            serde_json::from_slice(&read(name, "json")).map_err(|e| e.to_string())?;
        if twin == msg.json() {
            Ok(())
        } else {
            Err(format!("twin {twin}\n  expected {}", msg.json()))
        }
    });
}

/// What another language's test does: read the golden bytes with a generic
/// MessagePack decoder and compare with the JSON twin.
#[test]
fn a_generic_msgpack_reader_sees_in_each_golden_file_what_its_twin_says() {
    each_fixture(|name, _| {
        let generic: serde_json::Value =
            rmp_serde::from_slice(&read(name, "msgpack")).map_err(|e| e.to_string())?;
        let twin: serde_json::Value =
            serde_json::from_slice(&read(name, "json")).map_err(|e| e.to_string())?;
        if generic == twin {
            Ok(())
        } else {
            Err(format!("msgpack reads as {generic}\n  twin says {twin}"))
        }
    });
}

#[test]
fn the_fixture_folder_holds_exactly_the_canonical_fixtures() {
    bless_if_asked();
    let expected: BTreeSet<String> = canonical()
        .iter()
        .flat_map(|(name, _)| [format!("{name}.msgpack"), format!("{name}.json")])
        .collect();
    let found: BTreeSet<String> = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(found, expected);
}

#[test]
fn every_message_type_and_every_command_has_a_fixture() {
    let names: BTreeSet<&str> = canonical().iter().map(|(name, _)| *name).collect();
    for stream in [
        "device_state",
        "feedback",
        "status",
        "roadmap_delta",
        "path",
    ] {
        assert!(names.contains(stream), "{stream}");
    }
    for cmd in hrrtc_proto::Command::NAMES {
        assert!(names.contains(format!("request_{cmd}").as_str()), "{cmd}");
    }
    for reply in [
        "reply_hello",
        "reply_ok",
        "reply_get_status",
        "reply_get_path",
        "reply_get_scene",
        "reply_get_mesh",
        "reply_error",
    ] {
        assert!(names.contains(reply), "{reply}");
    }
}
