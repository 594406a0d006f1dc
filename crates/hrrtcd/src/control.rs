//! The control thread: owns the control socket and answers every request
//! exactly once, with a structured error when it cannot act on it (garbage
//! included).
//!
//! The socket is a ROUTER that does REP's job (REQ and DEALER clients see
//! no difference): libzmq's REP keeps routing state from one request to the
//! next, and after a hostile peer's malformed request from a connection that
//! has since closed, it lost the reply to the next, legitimate client. Here
//! each reply's envelope is taken from its own request only. Loading a
//! scene happens here, so the planner only checks it and swaps it in;
//! commands that change the planner are handed to the planner thread, which
//! takes them between two iterations. What it reads (the scene, the
//! parameters, the solution, the status) it reads from the planner's board
//! and the status view, without asking the planner.

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::Sender;
use hrrtc_core::scene::Scene;
use hrrtc_proto::{
    decode_request, encode, Command as Request, ErrorCode, HelloInfo, Reply, Response,
    PROTOCOL_VERSION,
};

use hrrtc_link::socket;
use hrrtc_link::DropLog;

use crate::planner::{Ack, Command, Order};
use crate::scene::SceneCtx;
use crate::scene_wire;
use crate::shutdown::{Shutdown, Trigger};
use crate::status::StatusView;
use crate::MAX_PARTS;

/// How long a wait on the socket lasts before the stop signal is checked.
const TICK: Duration = Duration::from_millis(20);

/// How long a request waits for the planner thread (one iteration, at most a
/// few milliseconds, plus a scene swap) before it is answered `internal`.
const PLANNER_TIMEOUT: Duration = Duration::from_secs(10);

pub const SERVER: &str = concat!("hrrtcd ", env!("CARGO_PKG_VERSION"));

/// Why `load_scene` names no file it may read.
#[derive(Debug, thiserror::Error)]
enum SceneFileError {
    // The replies go to a peer: they name no directory of the daemon's.
    #[error("scenes are named relative to the daemon's scene directory, without '..'")]
    Outside,
    #[error("the daemon's scene directory cannot be read: {why}")]
    Directory { why: std::io::Error },
    #[error("{0}")]
    Unresolved(std::io::Error),
}

pub struct Control {
    pub socket: hrrtc_link::socket::Guarded,
    pub status: Arc<StatusView>,
    pub planner: Sender<Order>,
    /// `load_scene` reads only below this directory.
    pub scene_dir: PathBuf,
    /// A `shutdown` request fires it.
    pub stop: Trigger,
    pub shutdown: Shutdown,
}

impl Control {
    /// The file `load_scene` names: a path relative to the scene directory
    /// (`.toml` may be left out), which must stay inside it, symlinks
    /// resolved. A peer on the control socket may not read the host's files.
    fn scene_file(&self, name: &str) -> Result<PathBuf, SceneFileError> {
        let refuse = || SceneFileError::Outside;
        let relative = Path::new(name);
        if name.is_empty()
            || !relative
                .components()
                .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
        {
            return Err(refuse());
        }
        let mut file = self.scene_dir.join(relative);
        if file.extension().is_none() {
            file.set_extension("toml");
        }
        let dir = self.scene_dir.canonicalize().map_err(|why| {
            tracing::error!(dir = %self.scene_dir.display(), "scene directory: {why}");
            SceneFileError::Directory { why }
        })?;
        let real = file.canonicalize().map_err(SceneFileError::Unresolved)?;
        if !real.starts_with(&dir) {
            return Err(refuse());
        }
        Ok(real)
    }

    pub fn run(self) {
        let mut log = DropLog::new("control");
        while !self.shutdown.fired() {
            if !socket::readable(&self.socket, TICK) {
                continue;
            }
            let received = match socket::recv(&self.socket, MAX_PARTS) {
                Ok(Some(r)) => r,
                Ok(None) => continue,
                Err(e) => {
                    log.refused(&format_args!("receive failed: {e}"));
                    continue;
                }
            };
            // ROUTER gives [peer id, the peer's frames...]. A REQ peer's
            // frames are [empty delimiter, request]; the reply goes back
            // behind the same envelope. A peer without a delimiter (a bare
            // DEALER) is answered in its own framing.
            let frames = &received.frames;
            if frames.is_empty() {
                continue;
            }
            let split = match frames[1..].iter().position(|f| f.is_empty()) {
                Some(i) => i + 2,
                None => 1,
            };
            let mut envelope: Vec<&[u8]> = frames[..split].iter().map(|f| &f[..]).collect();
            let body = &frames[split..];
            let (reply, shutdown) = if received.parts != frames.len() || body.len() != 1 {
                let why = format!(
                    "a request is one frame, got {}",
                    received.parts.saturating_sub(split)
                );
                log.refused(&why);
                (Reply::error(None, ErrorCode::BadRequest, why), false)
            } else {
                match decode_request(&body[0]) {
                    Ok(req) => {
                        tracing::debug!(id = req.id, cmd = req.command.name(), "request");
                        let shutdown = matches!(req.command, Request::Shutdown);
                        (self.answer(req.id, req.command), shutdown)
                    }
                    Err(rejection) => {
                        log.refused(&rejection);
                        (rejection.reply(), false)
                    }
                }
            };
            let bytes = encode(&reply).unwrap_or_else(|e| {
                let fallback = Reply::error(reply.id, ErrorCode::Internal, clip(e.to_string()));
                encode(&fallback).unwrap_or_default()
            });
            envelope.push(&bytes);
            if let Err(e) = self.socket.send_multipart(envelope, zmq::DONTWAIT) {
                log.refused(&format_args!("reply not sent: {e}"));
            }
            if shutdown {
                tracing::info!("shutdown requested over the control socket");
                self.stop.fire();
            }
        }
    }

    fn answer(&self, id: u64, command: Request) -> Reply {
        let done = |r: Result<Response, (ErrorCode, String)>| match r {
            Ok(response) => Reply::ok(id, response),
            Err((code, message)) => Reply::error(Some(id), code, clip(message)),
        };
        done(match command {
            Request::Hello { client } => {
                tracing::info!(client = %client, "hello");
                Ok(Response::Hello(HelloInfo {
                    protocol: PROTOCOL_VERSION,
                    server: SERVER.into(),
                    scene: self.scene().map(|c| c.scene.name.clone()),
                }))
            }
            Request::LoadScene { path } => match self.scene_file(&path) {
                Err(why) => Err((ErrorCode::SceneError, format!("{path}: {why}"))),
                // Its meshes stay inside the directory too, and the errors
                // name files relative to it.
                Ok(file) => match Scene::load_within(&file, &self.scene_dir) {
                    Ok(scene) => self
                        .order(Command::LoadScene(Arc::new(SceneCtx::new(scene, &file))))
                        .map(|()| Response::LoadScene),
                    Err(e) => Err((ErrorCode::SceneError, format!("{path}: {e}"))),
                },
            },
            Request::SetParams(p) => {
                let current = self.status.planner.params.borrow().clone();
                match current.with(&p) {
                    Ok(params) => self
                        .order(Command::SetParams(params))
                        .map(|()| Response::SetParams),
                    Err(why) => Err((ErrorCode::InvalidParam, why.to_string())),
                }
            }
            Request::GetParams => {
                let params = self.status.planner.params.borrow().clone();
                let scene = self.scene();
                Ok(Response::GetParams(
                    params.values(scene.as_ref().map(|c| c.scene.as_ref())),
                ))
            }
            Request::Start => self.order(Command::Start).map(|()| Response::Start),
            Request::Pause => self.order(Command::Pause).map(|()| Response::Pause),
            Request::Reset => self.order(Command::Reset).map(|()| Response::Reset),
            Request::GetStatus => Ok(Response::GetStatus(Box::new(self.status.status()))),
            Request::GetPath => match self.status.planner.solution.borrow().clone() {
                Some(s) => Ok(Response::GetPath(s.path.clone())),
                None => Err((
                    ErrorCode::NoPath,
                    "no solution yet: start and goal are not connected".into(),
                )),
            },
            Request::Shutdown => Ok(Response::Shutdown),
            Request::GetScene { first } => {
                // The generation read before the scene (the planner swaps
                // the scene in, then starts the next generation): a load in
                // between pairs the new scene with an older generation,
                // which the client sees change later, never the reverse.
                let generation = self.status.planner.published.generation();
                match self.scene() {
                    None => Err((ErrorCode::NoScene, "no scene is loaded".into())),
                    Some(c) if first > 0 && first >= c.scene.world.obstacles.len() as u64 => Err((
                        ErrorCode::InvalidParam,
                        format!(
                            "first: the scene has {} obstacles, numbered from 0",
                            c.scene.world.obstacles.len()
                        ),
                    )),
                    Some(c) => Ok(Response::GetScene(Box::new(scene_wire::scene_info(
                        &c.scene, first, generation,
                    )))),
                }
            }
            Request::GetMesh { mesh, chunk } => match self.scene() {
                None => Err((ErrorCode::NoScene, "no scene is loaded".into())),
                Some(c) => scene_wire::mesh_chunk(&c.scene, mesh, chunk)
                    .map(Response::GetMesh)
                    .map_err(|why| (ErrorCode::InvalidParam, why.to_string())),
            },
            Request::GetRoadmap {
                first_node,
                first_edge,
            } => {
                let page = self.status.planner.published.page(first_node, first_edge);
                Ok(Response::GetRoadmap(Box::new(page)))
            }
        })
    }

    fn scene(&self) -> Option<Arc<SceneCtx>> {
        self.status.planner.scene.borrow().clone()
    }

    fn order(&self, command: Command) -> Ack {
        let (ack, answer) = crossbeam_channel::bounded(1);
        let internal = |why: &str| (ErrorCode::Internal, why.to_string());
        self.planner
            .send_timeout(Order { command, ack }, PLANNER_TIMEOUT)
            .map_err(|_| internal("the planner thread is not taking commands"))?;
        answer
            .recv_timeout(PLANNER_TIMEOUT)
            .map_err(|_| internal("the planner thread did not answer"))?
    }
}

/// Error messages are capped well inside the protocol's string limit.
fn clip(s: String) -> String {
    match s.char_indices().nth(500) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s,
    }
}
