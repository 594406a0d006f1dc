//! The daemon's reply: `{v, id, ok, cmd, error, result}`, one per request
//! (PROTOCOL.md section 10), with what each command returns on success, how
//! a reply is laid out in its frame and read back, and the rules a result
//! must keep before it is sent.

use serde::{Deserialize, Serialize};

use super::error::{ErrorCode, Rejection, ReplyError};
use super::hello::{validate_hello_info, HelloInfo};
use super::params::{validate_param_values, ParamValues};
use crate::codec::{clip, from_body, wire::Wire, DecodeError, Head, Loose, Message};
use crate::scene::{validate_chunk, validate_scene, MeshChunk, SceneInfo};
use crate::stream::{
    validate_path, validate_roadmap_page, validate_status, Path, RoadmapPage, Status,
};
use crate::validate::{self as check, Invalid};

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
    /// Boxed: a page of nodes and edges is large.
    GetRoadmap(Box<RoadmapPage>),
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
            Response::GetRoadmap(_) => "get_roadmap",
        }
    }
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
    Roadmap(&'a RoadmapPage),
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
                    Response::GetRoadmap(p) => ResultOut::Roadmap(p),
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
            Some("get_roadmap") => read(payload, |p| Response::GetRoadmap(Box::new(p))),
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
            Ok(Response::GetRoadmap(p)) => validate_roadmap_page(p).map_err(in_result),
            Ok(_) => Ok(()),
        }
    }
}

fn in_result(mut e: Invalid) -> Invalid {
    e.field = format!("result.{}", e.field);
    e
}

impl Rejection {
    /// The error reply to send; it always encodes. Here rather than beside
    /// `Rejection`, so that replies depend on errors and not both ways.
    pub fn reply(&self) -> Reply {
        Reply::error(self.id, self.code, clip(&self.cause.to_string(), 240))
    }
}
