//! A client's request: the envelope `{v, id, cmd, ...arguments}` (PROTOCOL.md
//! section 10), the thirteen commands with the argument keys each takes, and
//! [`decode_request`], which reads any frame, however malformed, into either
//! a request or the [`Rejection`] to answer it with.

use serde::{Deserialize, Serialize};

use super::error::{ErrorCode, Rejection};
use super::params::{Params, Shooter};
use crate::codec::{clip, from_body, read_head, wire::Wire, DecodeError, Head, Loose, Message};
use crate::validate::{self as check, invalid, Invalid, Problem};

/// A request: the client's `id`, echoed in the reply, and the command.
/// On the wire: `{v, id, cmd, ...arguments}`.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Request {
    /// Chosen by the client, echoed in the reply; any u64.
    pub id: u64,
    #[serde(flatten)]
    pub command: Command,
}

/// A command, named on the wire by `cmd`, with its arguments beside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "cmd", rename_all = "snake_case")]
pub enum Command {
    /// Checks the protocol version and learns the daemon's name and scene.
    /// The first request a client sends.
    Hello {
        /// The client's name, for the daemon's log.
        client: String,
    },
    /// Loads a scene file, named relative to the daemon's scene directory
    /// (`.toml` may be left out; nothing outside it), and resets the
    /// planner; the roadmap starts again from node 0.
    LoadScene { path: String },
    /// Changes some planner parameters; the others keep their values.
    SetParams(Params),
    /// Starts planning, or resumes it after `pause`.
    Start,
    /// Pauses planning; the roadmap is kept.
    Pause,
    /// Discards the roadmap and the solution; the scene and parameters stay.
    Reset,
    /// Replies with every planner parameter's value
    /// ([`ParamValues`](crate::ParamValues)).
    GetParams,
    /// Replies with a [`Status`](crate::Status).
    GetStatus,
    /// Replies with the solution [`Path`](crate::Path), or `no_path`.
    GetPath,
    /// Replies, then stops the daemon cleanly.
    Shutdown,
    /// Replies with the loaded scene ([`SceneInfo`](crate::SceneInfo)): its
    /// bounds, start, goal, part, and the obstacles from number `first` on,
    /// as many as fit.
    GetScene {
        #[serde(default)]
        first: u64,
    },
    /// Replies with one chunk of a mesh that `get_scene` names
    /// ([`MeshChunk`](crate::MeshChunk)).
    GetMesh { mesh: u64, chunk: u64 },
    /// Replies with a page of the roadmap as the deltas have carried it
    /// ([`RoadmapPage`](crate::RoadmapPage)): nodes from `first_node` on,
    /// edges from `first_edge` on, so a client that missed deltas catches
    /// up from where it stands.
    GetRoadmap {
        #[serde(default)]
        first_node: u64,
        #[serde(default)]
        first_edge: u64,
    },
}

impl Command {
    /// Every command's `cmd`.
    pub const NAMES: [&'static str; 13] = [
        "hello",
        "load_scene",
        "set_params",
        "get_params",
        "start",
        "pause",
        "reset",
        "get_status",
        "get_path",
        "shutdown",
        "get_scene",
        "get_mesh",
        "get_roadmap",
    ];

    /// The command's `cmd`.
    pub fn name(&self) -> &'static str {
        match self {
            Command::Hello { .. } => "hello",
            Command::LoadScene { .. } => "load_scene",
            Command::SetParams(_) => "set_params",
            Command::GetParams => "get_params",
            Command::Start => "start",
            Command::Pause => "pause",
            Command::Reset => "reset",
            Command::GetStatus => "get_status",
            Command::GetPath => "get_path",
            Command::Shutdown => "shutdown",
            Command::GetScene { .. } => "get_scene",
            Command::GetMesh { .. } => "get_mesh",
            Command::GetRoadmap { .. } => "get_roadmap",
        }
    }

    /// The argument keys a command takes, `None` for an unknown command.
    pub fn arguments(name: &str) -> Option<&'static [&'static str]> {
        Some(match name {
            "hello" => &["client"],
            "load_scene" => &["path"],
            "set_params" => &Params::FIELDS,
            "get_scene" => &["first"],
            "get_mesh" => &["mesh", "chunk"],
            "get_roadmap" => &["first_node", "first_edge"],
            "get_params" | "start" | "pause" | "reset" | "get_status" | "get_path" | "shutdown" => {
                &[]
            }
            _ => return None,
        })
    }

    fn validate(&self) -> Result<(), Invalid> {
        match self {
            Command::Hello { client } => check::text("client", client, false),
            Command::LoadScene { path } => check::text("path", path, false),
            Command::SetParams(p) => p.check(),
            _ => Ok(()),
        }
    }
}

/// Decodes a control request, or says what to reply to a frame that is not
/// one. Checks, in order: size, one map, `v`, `id`, `cmd`, the command's
/// argument keys (an unknown key is refused, so a misspelt parameter is never
/// silently ignored), a `shooter` string that names no shooter
/// (`invalid_param`), the arguments' types, then their values.
pub fn decode_request(payload: &[u8]) -> Result<Request, Rejection> {
    let head = read_head(Request::KIND, payload).map_err(|cause| Rejection::new(None, cause))?;
    head.check_version()
        .map_err(|cause| Rejection::new(Loose::int(&head.id), cause))?;
    let request = request_from(payload, &head)?;
    request.validate().map_err(|source| {
        Rejection::new(
            Some(request.id),
            DecodeError::Invalid {
                kind: Request::KIND,
                source,
            },
        )
    })?;
    Ok(request)
}

fn request_from(payload: &[u8], head: &Head) -> Result<Request, Rejection> {
    let bad =
        |id, reason: String| Rejection::new(id, DecodeError::undecodable(Request::KIND, reason));
    let id = Loose::int(&head.id).ok_or_else(|| bad(None, "no integer `id`".into()))?;
    let name = Loose::text(&head.cmd).ok_or_else(|| bad(Some(id), "no string `cmd`".into()))?;
    let Some(arguments) = Command::arguments(name) else {
        return Err(Rejection {
            code: ErrorCode::UnknownCommand,
            ..bad(Some(id), format!("unknown command {:?}", clip(name, 64)))
        });
    };
    let unknown = head
        .keys
        .iter()
        .find(|k| !matches!(k.as_str(), "v" | "id" | "cmd") && !arguments.contains(&k.as_str()));
    if let Some(key) = unknown {
        return Err(bad(
            Some(id),
            format!("{name} takes no argument {:?}", clip(key, 64)),
        ));
    }
    // A string that names no shooter is an argument out of its range, not a
    // malformed request: say so before serde refuses it as a type error.
    if let Some(Loose::Text(s)) = &head.shooter {
        if Shooter::from_name(s).is_none() {
            let source = invalid(
                "shooter",
                Problem::NotOneOf {
                    found: clip(s, 64),
                    expected: &Shooter::NAMES,
                },
            );
            return Err(Rejection::new(
                Some(id),
                DecodeError::Invalid {
                    kind: Request::KIND,
                    source,
                },
            ));
        }
    }
    let command =
        from_body(Request::KIND, payload).map_err(|cause| Rejection::new(Some(id), cause))?;
    Ok(Request { id, command })
}

impl Wire for Request {
    fn to_body(&self) -> Result<Vec<u8>, rmp_serde::encode::Error> {
        crate::codec::to_body(self)
    }

    fn from_body(payload: &[u8], head: &Head) -> Result<Self, DecodeError> {
        request_from(payload, head).map_err(|r| r.cause)
    }
}

impl Message for Request {
    const KIND: &'static str = "request";

    fn validate(&self) -> Result<(), Invalid> {
        self.command.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Response;
    use crate::stream::Path;

    #[test]
    fn every_command_name_is_known_and_matches_its_variant() {
        for name in Command::NAMES {
            assert!(Command::arguments(name).is_some(), "{name}");
        }
        assert_eq!(Command::arguments("launch"), None);
        assert_eq!(Command::GetPath.name(), "get_path");
        assert_eq!(
            Response::GetPath(Path {
                waypoints: vec![],
                length: 0.0,
                time_s: 0.0,
                sources: vec![],
            })
            .command(),
            "get_path"
        );
    }
}
