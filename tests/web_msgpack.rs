//! The page's MessagePack decoder (`crates/hrrtcd/web/app/msgpack.js`) on
//! hostile bytes, run by Node: a key named `__proto__` stays a key of its
//! map and reaches no object's prototype, a key that is not a string is
//! refused, and a count that the bytes cannot hold is refused before
//! anything is allocated for it.

use std::path::Path;
use std::process::Command;

/// Runs `body` as an ES module with `decodeAll` imported; its stdout.
fn node(body: &str) -> String {
    let module = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/hrrtcd/web/app/msgpack.js");
    let script = format!(
        "import {{ decodeAll, encode }} from 'file://{}';\n{body}",
        module.display()
    );
    let out = Command::new("node")
        .args(["--input-type=module", "-e", &script])
        .output()
        .expect("node runs (Debian's nodejs, as .ci/run installs)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn a_proto_key_stays_in_its_map_and_bad_keys_and_counts_are_refused() {
    let out = node(
        r#"
const bytes = (...b) => new Uint8Array(b);
const key = (s) => [0xa0 | s.length, ...new TextEncoder().encode(s)];
const attempt = (b) => { try { decodeAll(b); return 'accepted'; } catch (e) { return e.message; } };
// {"__proto__": {"polluted": true}}
const [m] = decodeAll(bytes(0x81, ...key('__proto__'), 0x81, ...key('polluted'), 0xc3));
console.log(JSON.stringify({
  own: Object.keys(m),
  inside: m['__proto__'].polluted === true,
  prototype: Object.getPrototypeOf(m) === null,
  polluted: ({}).polluted === undefined ? 'no' : 'yes',
  // {1: 2}: an integer key.
  integer_key: attempt(bytes(0x81, 0x01, 0x02)),
  // An array of 2^32 - 1 elements in six bytes.
  huge_array: attempt(bytes(0xdd, 0xff, 0xff, 0xff, 0xff, 0xc0)),
  huge_map: attempt(bytes(0xdf, 0xff, 0xff, 0xff, 0xff, 0xc0)),
  // What the daemon sends still reads back.
  round_trip: JSON.stringify(decodeAll(encode({ v: 2, seq: 7, pose: [0.5, 1, 2] }))[0]),
}));
"#,
    );
    let found: serde_json::Value = serde_json::from_str(out.trim()).expect(&out);
    assert_eq!(found["own"], serde_json::json!(["__proto__"]), "{found}");
    assert_eq!(found["inside"], true, "{found}");
    assert_eq!(found["prototype"], true, "{found}");
    assert_eq!(found["polluted"], "no", "{found}");
    assert_eq!(
        found["integer_key"],
        "msgpack: a map key that is not a string"
    );
    assert_eq!(found["huge_array"], "msgpack: truncated");
    assert_eq!(found["huge_map"], "msgpack: truncated");
    assert_eq!(found["round_trip"], r#"{"v":2,"seq":7,"pose":[0.5,1,2]}"#);
}
