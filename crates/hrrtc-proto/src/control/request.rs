//! The control socket: a client's [`Request`] and the daemon's [`Reply`].
//! A ZeroMQ REP socket must answer every request before it can take the
//! next, so [`decode_request`] turns any frame, however malformed, into either
//! a request or a [`Rejection`] that carries the structured error reply to
//! send back.

use serde::{Deserialize, Serialize};

use super::error::{ErrorCode, Rejection, ReplyError};
use super::hello::{validate_hello_info, HelloInfo};
use super::params::{validate_param_values, ParamValues, Params, Shooter};
use crate::codec::{clip, from_body, read_head, wire::Wire, DecodeError, Head, Loose, Message};
use crate::scene::{validate_chunk, validate_scene, MeshChunk, SceneInfo};
use crate::stream::{validate_path, validate_status, Path, Status};
use crate::validate::{self as check, invalid, Invalid, Problem};

/// A request: the client's `id`, echoed in the reply, and the command.
/// On the wire: `{v, id, cmd, ...arguments}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Request {
    /// Chosen by the client, echoed in the reply; any u64.
    pub id: u64,
    #[serde(flatten)]
    pub command: Command,
}

/// A command, named on the wire by `cmd`, with its arguments beside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cmd", rename_all = "snake_case")]
pub enum Command {
    /// Checks the protocol version and learns the daemon's name and scene.
    /// The first request a client sends.
    Hello {
        /// The client's name, for the daemon's log.
        client: String,
    },
    /// Loads a scene file (a path on the daemon's machine) and resets the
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
    /// Replies with every planner parameter's value ([`ParamValues`]).
    GetParams,
    /// Replies with a [`Status`].
    GetStatus,
    /// Replies with the solution [`Path`], or `no_path`.
    GetPath,
    /// Replies, then stops the daemon cleanly.
    Shutdown,
    /// Replies with the loaded scene ([`SceneInfo`]): its bounds, start,
    /// goal, part, and the obstacles from number `first` on, as many as fit.
    GetScene {
        #[serde(default)]
        first: u64,
    },
    /// Replies with one chunk of a mesh that `get_scene` names
    /// ([`MeshChunk`]).
    GetMesh { mesh: u64, chunk: u64 },
}

impl Command {
    /// Every command's `cmd`.
    pub const NAMES: [&'static str; 12] = [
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

/// The daemon's answer to one request.
///
/// On the wire: `{v, id, ok, cmd, error, result}`: a success has `ok` true,
/// `cmd` the command it answers, `error` nil and `result` a map (empty for
/// commands that return nothing); a failure has `ok` false, `cmd` nil,
/// `error` `{code, message}` and `result` nil.
#[derive(Clone, Debug, PartialEq)]
pub struct Reply {
    /// The request's `id`; `None` when the request was too broken to have one.
    pub id: Option<u64>,
    pub outcome: Result<Response, ReplyError>,
}

impl Reply {
    pub fn ok(id: u64, response: Response) -> Self {
        Reply {
            id: Some(id),
            outcome: Ok(response),
        }
    }

    pub fn error(id: Option<u64>, code: ErrorCode, message: impl Into<String>) -> Self {
        Reply {
            id,
            outcome: Err(ReplyError {
                code,
                message: message.into(),
            }),
        }
    }
}

/// What a successful command returns, one variant per command.
#[derive(Clone, Debug, PartialEq)]
pub enum Response {
    Hello(HelloInfo),
    LoadScene,
    SetParams,
    GetParams(ParamValues),
    Start,
    Pause,
    Reset,
    /// Boxed: a status is several times larger than any other answer.
    GetStatus(Box<Status>),
    GetPath(Path),
    Shutdown,
    /// Boxed: a page of obstacles is large.
    GetScene(Box<SceneInfo>),
    GetMesh(MeshChunk),
}

impl Response {
    /// The `cmd` of the command this answers.
    pub fn command(&self) -> &'static str {
        match self {
            Response::Hello(_) => "hello",
            Response::LoadScene => "load_scene",
            Response::SetParams => "set_params",
            Response::GetParams(_) => "get_params",
            Response::Start => "start",
            Response::Pause => "pause",
            Response::Reset => "reset",
            Response::GetStatus(_) => "get_status",
            Response::GetPath(_) => "get_path",
            Response::Shutdown => "shutdown",
            Response::GetScene(_) => "get_scene",
            Response::GetMesh(_) => "get_mesh",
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

/// The reply as it is laid out on the wire.
#[derive(Serialize)]
struct ReplyOut<'a> {
    id: Option<u64>,
    ok: bool,
    cmd: Option<&'static str>,
    error: Option<&'a ReplyError>,
    result: Option<ResultOut<'a>>,
}

#[derive(Serialize)]
#[serde(untagged)]
enum ResultOut<'a> {
    Hello(&'a HelloInfo),
    Params(&'a ParamValues),
    Status(&'a Status),
    Path(&'a Path),
    Scene(&'a SceneInfo),
    Mesh(&'a MeshChunk),
    Nothing(Nothing),
}

/// The empty map of commands that return nothing.
#[derive(Serialize, Deserialize)]
struct Nothing {}

#[derive(Deserialize)]
struct ReplyIn<R> {
    id: Option<u64>,
    ok: bool,
    error: Option<ReplyError>,
    result: Option<R>,
}

impl Serialize for Reply {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (ok, cmd, error, result) = match &self.outcome {
            Err(e) => (false, None, Some(e), None),
            Ok(r) => {
                let result = match r {
                    Response::Hello(h) => ResultOut::Hello(h),
                    Response::GetParams(p) => ResultOut::Params(p),
                    Response::GetStatus(st) => ResultOut::Status(st),
                    Response::GetPath(p) => ResultOut::Path(p),
                    Response::GetScene(s) => ResultOut::Scene(s),
                    Response::GetMesh(m) => ResultOut::Mesh(m),
                    _ => ResultOut::Nothing(Nothing {}),
                };
                (true, Some(r.command()), None, Some(result))
            }
        };
        ReplyOut {
            id: self.id,
            ok,
            cmd,
            error,
            result,
        }
        .serialize(s)
    }
}

impl Reply {
    fn from_wire(payload: &[u8], head: &Head) -> Result<Reply, DecodeError> {
        fn read<R: serde::de::DeserializeOwned>(
            payload: &[u8],
            wrap: impl FnOnce(R) -> Response,
        ) -> Result<Reply, DecodeError> {
            let r: ReplyIn<R> = from_body(Reply::KIND, payload)?;
            let outcome = match (r.ok, r.error, r.result) {
                (true, None, Some(result)) => Ok(wrap(result)),
                (false, Some(error), _) => Err(error),
                (true, ..) => {
                    return Err(DecodeError::undecodable(
                        Reply::KIND,
                        "`ok` is true but `result` is nil or `error` is not",
                    ))
                }
                (false, None, _) => {
                    return Err(DecodeError::undecodable(
                        Reply::KIND,
                        "`ok` is false and `error` is nil",
                    ))
                }
            };
            Ok(Reply { id: r.id, outcome })
        }
        let nothing = |response: Response| move |_: Nothing| response;
        match Loose::text(&head.cmd) {
            // An error reply names no command.
            None => read(payload, |_: Nothing| Response::Shutdown).and_then(|r| match r.outcome {
                Err(_) => Ok(r),
                Ok(_) => Err(DecodeError::undecodable(
                    Reply::KIND,
                    "a successful reply without a string `cmd`",
                )),
            }),
            Some("hello") => read(payload, Response::Hello),
            Some("get_params") => read(payload, Response::GetParams),
            Some("get_status") => read(payload, Response::GetStatus),
            Some("get_path") => read(payload, Response::GetPath),
            Some("get_scene") => read(payload, |s| Response::GetScene(Box::new(s))),
            Some("get_mesh") => read(payload, Response::GetMesh),
            Some("load_scene") => read(payload, nothing(Response::LoadScene)),
            Some("set_params") => read(payload, nothing(Response::SetParams)),
            Some("start") => read(payload, nothing(Response::Start)),
            Some("pause") => read(payload, nothing(Response::Pause)),
            Some("reset") => read(payload, nothing(Response::Reset)),
            Some("shutdown") => read(payload, nothing(Response::Shutdown)),
            Some(other) => Err(DecodeError::undecodable(
                Reply::KIND,
                format!("a reply to unknown command {:?}", clip(other, 64)),
            )),
        }
    }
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

impl Wire for Reply {
    fn to_body(&self) -> Result<Vec<u8>, rmp_serde::encode::Error> {
        crate::codec::to_body(self)
    }

    fn from_body(payload: &[u8], head: &Head) -> Result<Self, DecodeError> {
        Reply::from_wire(payload, head)
    }
}

impl Message for Reply {
    const KIND: &'static str = "reply";

    fn validate(&self) -> Result<(), Invalid> {
        match &self.outcome {
            Err(e) => check::text("error.message", &e.message, true),
            Ok(Response::Hello(h)) => validate_hello_info(h).map_err(in_result),
            Ok(Response::GetParams(p)) => validate_param_values(p).map_err(in_result),
            Ok(Response::GetStatus(s)) => validate_status(s).map_err(in_result),
            Ok(Response::GetPath(p)) => validate_path(p).map_err(in_result),
            Ok(Response::GetScene(s)) => validate_scene(s).map_err(in_result),
            Ok(Response::GetMesh(m)) => validate_chunk(m).map_err(in_result),
            Ok(_) => Ok(()),
        }
    }
}

fn in_result(mut e: Invalid) -> Invalid {
    e.field = format!("result.{}", e.field);
    e
}

#[cfg(test)]
mod tests {
    use super::*;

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
