//! proto/schema.json is what the types say, and PROTOCOL.md's tables list
//! each message's keys as the schema does, in the same order: a front-end
//! author who reads either finds the other's keys, and the wire's order.

use std::path::PathBuf;

use serde_json::Value;

fn proto_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../proto")
}

fn schema() -> Value {
    hrrtc_proto::schema::document()
}

#[test]
fn the_schema_file_is_what_the_types_generate() {
    let generated = serde_json::to_string_pretty(&schema()).unwrap() + "\n";
    // proto/schema.json, and the Python client's copy of it.
    let client = proto_dir().join("../clients/python/hrrtc_client/schema.json");
    for file in [proto_dir().join("schema.json"), client] {
        if std::env::var_os("HRRTC_BLESS").is_some() {
            std::fs::write(&file, &generated).unwrap();
        }
        let on_disk = std::fs::read_to_string(&file).unwrap_or_default();
        assert!(
            on_disk == generated,
            "{} is not what hrrtc-proto generates: run \
             HRRTC_BLESS=1 cargo test -p hrrtc-proto --test schema and review the diff",
            file.display()
        );
    }
}

/// The keys of a definition, in order (`v` first for a message).
fn keys(doc: &Value, def: &str, with_version: bool) -> Vec<String> {
    let props = doc["$defs"][def]["properties"]
        .as_object()
        .unwrap_or_else(|| panic!("no properties in $defs/{def}"));
    let mut k: Vec<String> = with_version.then(|| "v".to_string()).into_iter().collect();
    k.extend(props.keys().cloned());
    k
}

/// The keys a PROTOCOL.md table lists: the first table after `anchor`, the
/// backticked names of each row's first cell, sub-keys (`contact.point`)
/// left out.
fn table_keys(doc: &str, anchor: &str) -> Vec<String> {
    let at = doc
        .find(anchor)
        .unwrap_or_else(|| panic!("PROTOCOL.md has no {anchor:?}"));
    let mut keys = Vec::new();
    let mut in_table = false;
    for line in doc[at..].lines() {
        if line.starts_with("| key |") {
            in_table = true;
            continue;
        }
        if !in_table {
            continue;
        }
        if !line.starts_with('|') {
            break;
        }
        let first = line.split('|').nth(1).unwrap_or("");
        for (i, part) in first.split('`').enumerate() {
            if i % 2 == 1 && !part.contains('.') {
                keys.push(part.to_string());
            }
        }
    }
    keys
}

#[test]
fn the_protocol_tables_list_each_messages_keys_in_wire_order() {
    let doc = std::fs::read_to_string(proto_dir().join("PROTOCOL.md")).unwrap();
    let schema = schema();
    let cases = [
        ("## 6. `device`: DeviceState", "DeviceState", true),
        ("## 7. `feedback`: Feedback", "Feedback", true),
        ("`plane` (ContactPlane)", "ContactPlane", false),
        ("`ellipse` (paper, section II.C", "Ellipse", false),
        ("## 8. `status`: Status", "Status", true),
        ("**RoadmapDelta**: new roadmap", "RoadmapDelta", true),
        ("**RoadmapPage** (the result", "RoadmapPage", false),
        ("**Path**: the solution", "Path", true),
        ("`set_params` parameters:", "Params", false),
        ("**Scene** (the result of `get_scene`)", "SceneInfo", false),
        ("**MeshChunk** (the result", "MeshChunk", false),
    ];
    let mut wrong = Vec::new();
    for (anchor, def, with_version) in cases {
        let table = table_keys(&doc, anchor);
        let types = keys(&schema, def, with_version);
        if table != types {
            wrong.push(format!(
                "{def}:\n  PROTOCOL.md {table:?}\n  schema      {types:?}"
            ));
        }
    }
    // The reply's envelope, which the schema spells out case by case.
    let reply = table_keys(&doc, "### Reply");
    let first_case = &schema["$defs"]["ReplyMessage"]["allOf"][0]["properties"];
    let cases: Vec<String> = first_case
        .as_object()
        .map(|m| m.keys().cloned().collect())
        .unwrap_or_default();
    let mut expected = vec!["v".to_string()];
    expected.extend(cases);
    if reply != expected {
        wrong.push(format!(
            "Reply:\n  PROTOCOL.md {reply:?}\n  schema      {expected:?}"
        ));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn every_fixture_has_the_keys_its_schema_requires_and_no_request_key_it_lacks() {
    // A shallow check here (the Python client's tests run a full JSON
    // Schema validator): each fixture's top-level keys are the message's,
    // the required ones present.
    let schema = schema();
    let dir = proto_dir().join("fixtures");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let def = match name.split('_').next().unwrap() {
            "device" => "DeviceState",
            "feedback" => "Feedback",
            "status" => "Status",
            "roadmap" => "RoadmapDelta",
            "path" => "Path",
            "request" | "reply" => continue,
            other => panic!("a fixture of unknown kind {other}: {name}"),
        };
        let value: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let allowed = keys(&schema, def, true);
        let required: Vec<String> = std::iter::once("v".to_string())
            .chain(
                schema["$defs"][def]["required"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|r| r.as_str().unwrap().to_string()),
            )
            .collect();
        for key in value.as_object().unwrap().keys() {
            assert!(allowed.contains(key), "{name}: key {key} not in {def}");
        }
        for key in &required {
            assert!(value.get(key).is_some(), "{name}: no {key}");
        }
        checked += 1;
    }
    assert!(checked >= 7, "{checked} stream fixtures checked");
}
