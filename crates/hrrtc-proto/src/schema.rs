//! The protocol's machine-readable schema, `proto/schema.json`: one JSON
//! Schema (draft 2020-12) document that describes every message, derived
//! from this crate's own types, so that it says what the encoder writes and
//! the decoder takes, keys in the order the messages carry them.
//!
//! `$defs` holds one definition per type (a `Status` as `get_status`
//! returns it, without `v`) and one per message as it goes over a socket,
//! named `<Type>Message`, with `v` first. `x-hrrtc-topics` maps each stream
//! topic to its message, `x-hrrtc-control` names the request and the reply.
//!
//! JSON Schema sees numbers, not MessagePack's types: an `integer` here is
//! a MessagePack integer on the wire (a float such as 5.0 is refused, as
//! PROTOCOL.md section 2 says), and the rules beyond shapes (unit
//! quaternions, magnitudes, an edge's ends) are section 11's, checked by
//! [`crate::validate`]. The schema is what a generated client needs to get
//! the shapes right; the fixtures and the daemon are the rest.

use schemars::generate::SchemaSettings;
use schemars::{JsonSchema, SchemaGenerator};
use serde_json::{json, Map, Value};

use crate::control::{Command, HelloInfo, ParamValues, Request};
use crate::scene::{MeshChunk, SceneInfo};
use crate::stream::{DeviceState, Feedback, Path, RoadmapDelta, RoadmapPage, Status};
use crate::topic::Topic;
use crate::PROTOCOL_VERSION;

/// Each stream topic and the type its payload is.
pub const TOPICS: [(Topic, &str); 5] = [
    (Topic::Device, "DeviceState"),
    (Topic::Feedback, "Feedback"),
    (Topic::Status, "Status"),
    (Topic::Roadmap, "RoadmapDelta"),
    (Topic::Path, "Path"),
];

/// The schema document, as proto/schema.json holds it.
pub fn document() -> Value {
    let mut generator = SchemaSettings::draft2020_12().into_generator();
    let mut messages = Map::new();
    for (name, schema) in [
        ("DeviceState", root::<DeviceState>(&mut generator)),
        ("Feedback", root::<Feedback>(&mut generator)),
        ("Status", root::<Status>(&mut generator)),
        ("RoadmapDelta", root::<RoadmapDelta>(&mut generator)),
        ("Path", root::<Path>(&mut generator)),
        ("Request", root::<Request>(&mut generator)),
        ("Reply", reply(&mut generator)),
    ] {
        messages.insert(format!("{name}Message"), versioned(schema));
    }
    // A request's keys are its command's and no other: a misspelt
    // parameter is refused, never ignored.
    if let Some(Value::Object(m)) = messages.get_mut("RequestMessage") {
        m.insert("unevaluatedProperties".into(), json!(false));
        m.insert("x-hrrtc-commands".into(), json!(Command::NAMES));
    }
    let mut defs: Map<String, Value> = generator
        .take_definitions(true)
        .into_iter()
        .collect::<Map<_, _>>();
    // An older daemon's status without `adaptive` drew with the paper's
    // spread and the set α, which no constant default can say.
    if let Some(Value::Object(adaptive)) = defs
        .get_mut("Status")
        .and_then(|s| s.pointer_mut("/properties/adaptive"))
    {
        adaptive.remove("default");
        adaptive.insert(
            "description".into(),
            json!(
                "The adaptive contact sampling now. Absent from older daemons: read it as \
                `{spread_scale: 1, alpha: <the status's alpha>, operator_stuck: false}`."
            ),
        );
    }
    defs.extend(messages);
    let topics: Map<String, Value> = TOPICS
        .iter()
        .map(|(t, name)| (t.as_str().to_string(), json!(format!("{name}Message"))))
        .collect();
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": format!("The hrrtc protocol, version {PROTOCOL_VERSION}"),
        "description": "Every message of proto/PROTOCOL.md, generated from the crate hrrtc-proto \
            (`cargo run -p hrrtc-proto --example schema`). A message on a socket is \
            `$defs/<Type>Message`; `x-hrrtc-topics` maps stream topics to them.",
        "x-hrrtc-protocol": PROTOCOL_VERSION,
        "x-hrrtc-topics": topics,
        "x-hrrtc-control": {"request": "RequestMessage", "reply": "ReplyMessage"},
        "$defs": defs,
    })
}

/// The schema of `T` as a definition of its own, referred to by name.
fn root<T: JsonSchema>(generator: &mut SchemaGenerator) -> Value {
    generator.subschema_for::<T>().to_value()
}

/// A message as it goes over a socket: `v` first, then the type's keys.
fn versioned(schema: Value) -> Value {
    json!({
        "type": "object",
        "properties": {
            "v": {"description": "The protocol version (section 3).", "const": PROTOCOL_VERSION},
        },
        "required": ["v"],
        "allOf": [schema],
    })
}

/// A reply: an error, or a success whose `result` is the command's.
fn reply(generator: &mut SchemaGenerator) -> Value {
    let error = generator.subschema_for::<crate::ReplyError>().to_value();
    let nothing = json!({"type": "object", "maxProperties": 0});
    let mut results: Vec<(&str, Value)> = vec![
        ("hello", generator.subschema_for::<HelloInfo>().to_value()),
        (
            "get_params",
            generator.subschema_for::<ParamValues>().to_value(),
        ),
        ("get_status", generator.subschema_for::<Status>().to_value()),
        ("get_path", generator.subschema_for::<Path>().to_value()),
        (
            "get_scene",
            generator.subschema_for::<SceneInfo>().to_value(),
        ),
        (
            "get_mesh",
            generator.subschema_for::<MeshChunk>().to_value(),
        ),
        (
            "get_roadmap",
            generator.subschema_for::<RoadmapPage>().to_value(),
        ),
    ];
    for name in Command::NAMES {
        if !results.iter().any(|(n, _)| *n == name) {
            results.push((name, nothing.clone()));
        }
    }
    let id = json!({"type": ["integer", "null"], "minimum": 0,
        "description": "The request's id; nil when the request was too broken to read one."});
    let mut cases = vec![json!({
        "type": "object",
        "description": "A failure: `code` to act on, `message` for people.",
        "properties": {
            "id": id,
            "ok": {"const": false},
            "cmd": {"type": "null"},
            "error": error,
            "result": {"type": "null"},
        },
        "required": ["id", "ok", "cmd", "error", "result"],
    })];
    for (name, result) in results {
        cases.push(json!({
            "type": "object",
            "description": format!("The success of `{name}`."),
            "properties": {
                "id": {"type": "integer", "minimum": 0},
                "ok": {"const": true},
                "cmd": {"const": name},
                "error": {"type": "null"},
                "result": result,
            },
            "required": ["id", "ok", "cmd", "error", "result"],
        }));
    }
    json!({
        "type": "object",
        "description": "A reply (section 10): `{v, id, ok, cmd, error, result}`.",
        "properties": {
            "id": {}, "ok": {}, "cmd": {}, "error": {}, "result": {},
        },
        "oneOf": cases,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn def<'a>(doc: &'a Value, name: &str) -> &'a Value {
        &doc["$defs"][name]
    }

    fn keys(schema: &Value) -> Vec<String> {
        schema["properties"]
            .as_object()
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default()
    }

    #[test]
    fn every_message_starts_with_v_and_keeps_the_wire_order() {
        let doc = document();
        let k = keys(def(&doc, "Status"));
        assert_eq!(&k[..3], ["t", "state", "iterations"], "{k:?}");
        let last = k.iter().position(|x| x == "adaptive").unwrap();
        assert_eq!(last, k.len() - 1, "{k:?}");
        for name in [
            "DeviceState",
            "Feedback",
            "RoadmapDelta",
            "Path",
            "Request",
            "Reply",
        ] {
            let m = def(&doc, &format!("{name}Message"));
            assert_eq!(
                keys(m).first().map(String::as_str),
                Some("v"),
                "{name}: {m}"
            );
            assert_eq!(m["required"][0], "v", "{name}");
        }
    }

    #[test]
    fn the_reply_has_a_case_for_every_command_and_one_for_errors() {
        let doc = document();
        let cases = def(&doc, "ReplyMessage")["allOf"][0]["oneOf"]
            .as_array()
            .unwrap()
            .clone();
        assert_eq!(cases.len(), Command::NAMES.len() + 1);
        for name in Command::NAMES {
            assert!(
                cases
                    .iter()
                    .any(|c| c["properties"]["cmd"]["const"] == name),
                "{name}"
            );
        }
    }

    #[test]
    fn every_topic_names_a_message_defined_in_the_document() {
        let doc = document();
        for (topic, message) in doc["x-hrrtc-topics"].as_object().unwrap() {
            assert!(def(&doc, message.as_str().unwrap()).is_object(), "{topic}");
        }
    }
}
