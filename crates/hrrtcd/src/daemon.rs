//! Starting and stopping a daemon: [`Daemon::start`] loads the scene, binds
//! the three sockets (so a busy port is an error there and then), and starts
//! the threads; the [`DaemonHandle`] it returns reads the status, stops the
//! daemon, and on [`DaemonHandle::join`] writes the path and the run summary.

use std::collections::BTreeMap;
use std::path::{Path as FsPath, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use hrrtc_core::planner::{PlannerBase, Problem};
use hrrtc_core::scene::Scene;
use hrrtc_proto::{Path, Status};
use serde::Serialize;

use crate::checkpoint::Checkpoint;
use crate::config::{DaemonConfig, Endpoints};
use crate::control::Control;
use crate::latest::Latest;
use crate::operator::OperatorThread;
use crate::planner::{PlannerThread, Resumed};
use crate::publisher::{PublishCounters, Publisher};
use crate::shared::{SceneCtx, Shared};
use crate::DaemonError;
use hrrtc_link::socket::{self, SocketOptions};

/// Receive queue of the device socket (messages): the DeviceThread drains it
/// to the newest, so this only bounds memory under a flood.
const DEVICE_QUEUE: i32 = 1000;
/// Send queue per subscriber (messages): a subscriber further behind than
/// this loses messages.
const PUBLISH_QUEUE: i32 = 1000;
const CONTROL_QUEUE: i32 = 100;
/// Messages waiting for the publisher thread.
const OUTGOING_QUEUE: usize = 1024;

pub struct Daemon;

impl Daemon {
    /// Starts a daemon; it runs until [`DaemonHandle::stop`], a `shutdown`
    /// request, or the handle is dropped.
    pub fn start(config: DaemonConfig) -> Result<DaemonHandle, DaemonError> {
        config.params.check().map_err(DaemonError::Config)?;
        if !(config.status_rate_hz.is_finite() && config.status_rate_hz > 0.0) {
            return Err(DaemonError::Config(format!(
                "the status rate must be > 0 Hz, got {}",
                config.status_rate_hz
            )));
        }
        let checkpoint = match (&config.checkpoint, config.resume) {
            (Some(path), true) => {
                let c = Checkpoint::load(path)?;
                if c.is_none() {
                    tracing::info!(file = %path.display(), "--resume: no checkpoint yet, starting afresh");
                }
                c
            }
            (None, true) => {
                return Err(DaemonError::Config(
                    "--resume needs a checkpoint file (--checkpoint)".into(),
                ))
            }
            _ => None,
        };
        // A checkpoint names its scene; --scene, when given, must be it.
        let scene_path = config
            .scene
            .clone()
            .or_else(|| checkpoint.as_ref().map(|c| c.run.scene_path.clone()));
        let scene = match &scene_path {
            Some(path) => {
                let scene = Scene::load(path).map_err(|source| DaemonError::Scene {
                    path: path.clone(),
                    source,
                })?;
                // The checks `load_scene` makes: a scene the planner refuses
                // (a start within δ/2 of an obstacle, say) is refused here,
                // not later by `start`.
                let settings = config.params.planner(&scene);
                PlannerBase::new(Problem::of(&scene), &scene.world, settings)
                    .map_err(|e| DaemonError::Config(format!("scene {}: {e}", path.display())))?;
                Some(Arc::new(SceneCtx::new(scene, path)))
            }
            None => None,
        };
        let resumed = match (&checkpoint, &scene) {
            (Some(c), Some(ctx)) => {
                let file = config.checkpoint.clone().unwrap_or_default();
                if ctx.digest != c.run.scene_digest {
                    return Err(DaemonError::Resume {
                        path: file,
                        why: format!(
                            "it was written on scene {} ({}), and {} is not that file as it was then; \
                             resume on that scene, or remove the checkpoint",
                            c.run.scene_name,
                            c.run.scene_path.display(),
                            ctx.path.display()
                        ),
                    });
                }
                Some(Resumed::new(ctx, c).map_err(|why| DaemonError::Resume { path: file, why })?)
            }
            _ => None,
        };
        let shared = Arc::new(Shared::new(config.params.clone()));
        if let Some(ctx) = &scene {
            shared.set_scene(ctx.clone());
        }

        let ctx = zmq::Context::new();
        let max = config.max_transport_frame;
        let e = &config.endpoints;
        // The web gateway connects to the daemon's own sockets with the
        // daemon's own keys.
        let curve = config.curve.clone().map(|mut c| {
            if config.web.is_some() {
                c.clients.insert(c.keys.public);
            }
            c
        });
        let security = |device| {
            curve
                .as_ref()
                .map_or(hrrtc_link::guard::Security::Null, |c| c.security(device))
        };
        let options = |queue| SocketOptions {
            max_message: max,
            queue,
            immediate: false,
            max_connections: socket::MAX_CONNECTIONS,
            security: security(false),
        };
        // One device owns the link: while it is connected, others are
        // refused (and counted), so no intruder's pose is ever guided.
        let device_options = SocketOptions {
            max_connections: config.max_devices,
            security: security(true),
            ..options(DEVICE_QUEUE)
        };
        let (device, device_at) = socket::bind(&ctx, zmq::SUB, &e.device, &device_options)?;
        device
            .set_subscribe(hrrtc_proto::Topic::Device.as_bytes())
            .map_err(hrrtc_link::socket_error("cannot subscribe on", &e.device))
            .map_err(DaemonError::Link)?;
        let (publish, publish_at) =
            socket::bind(&ctx, zmq::PUB, &e.publish, &options(PUBLISH_QUEUE))?;
        let (control, control_at) =
            socket::bind(&ctx, zmq::ROUTER, &e.control, &options(CONTROL_QUEUE))?;
        *crate::latest::lock(&shared.guards) = [&device, &publish, &control]
            .iter()
            .filter_map(|s| s.guard_counters().cloned())
            .collect();
        let endpoints = Endpoints {
            device: device_at,
            publish: publish_at,
            control: control_at,
        };
        tracing::info!(
            device = %endpoints.device,
            publish = %endpoints.publish,
            control = %endpoints.control,
            "hrrtcd listening"
        );

        let arrivals = Arc::new(Latest::default());
        let operator_states = Arc::new(Latest::default());
        let (out, outgoing) = crossbeam_channel::bounded(OUTGOING_QUEUE);
        let (orders_in, orders) = crossbeam_channel::bounded(16);
        let counters = Arc::new(PublishCounters::default());

        let mut threads = Vec::new();
        let mut checkpoint_thread = None;
        let spawn = |name: &str, f: Box<dyn FnOnce() + Send>| {
            std::thread::Builder::new()
                .name(name.into())
                .spawn(f)
                .map_err(DaemonError::Thread)
        };
        {
            let shared = shared.clone();
            let arrivals = arrivals.clone();
            threads.push(spawn(
                "hrrtcd-device",
                Box::new(move || crate::device::run(device, shared, arrivals)),
            )?);
        }
        let operator = OperatorThread {
            shared: shared.clone(),
            input: arrivals,
            planner: operator_states.clone(),
            out: out.clone(),
            guidance: config.guidance,
            stale_after: config.stale_after,
        };
        threads.push(spawn("hrrtcd-operator", Box::new(move || operator.run()))?);
        // The checkpoint thread starts with the resumed run as run 0.
        let checkpointer = match &config.checkpoint {
            Some(path) => {
                let (c, thread) = crate::checkpoint::spawn(
                    path.clone(),
                    config.checkpoint_every,
                    checkpoint.map(|c| (0, c)),
                )
                .map_err(DaemonError::Thread)?;
                checkpoint_thread = Some(thread);
                Some(c)
            }
            None => None,
        };
        let planner = PlannerThread {
            shared: shared.clone(),
            orders,
            operator: operator_states,
            out,
            max_nodes: config.max_nodes,
            checkpoint: checkpointer,
        };
        let (params, start) = (config.params.clone(), config.start);
        threads.push(spawn(
            "hrrtcd-planner",
            Box::new(move || planner.run(scene, params, start, resumed)),
        )?);
        // Joined after the planner, whose last checkpoint it writes.
        threads.extend(checkpoint_thread);
        let publisher = Publisher {
            socket: publish,
            shared: shared.clone(),
            input: outgoing,
            status_every: Duration::from_secs_f64(1.0 / config.status_rate_hz),
            counters: counters.clone(),
        };
        threads.push(spawn(
            "hrrtcd-publisher",
            Box::new(move || publisher.run()),
        )?);
        let control = Control {
            socket: control,
            shared: shared.clone(),
            planner: orders_in,
            scene_dir: config.scene_dir(),
        };
        threads.push(spawn("hrrtcd-control", Box::new(move || control.run()))?);
        let web = match &config.web {
            Some(w) => {
                let client = curve
                    .as_ref()
                    .map_or(hrrtc_link::guard::Security::Null, |c| {
                        hrrtc_link::guard::Security::Client(Arc::new(
                            hrrtc_link::guard::CurveClient {
                                keys: c.keys.clone(),
                                server: c.keys.public,
                            },
                        ))
                    });
                let gateway = crate::web::Gateway::start(
                    w,
                    &endpoints,
                    client,
                    shared.clone(),
                    shared.web.clone(),
                )?;
                let address = gateway.address;
                threads.extend(gateway.into_threads());
                Some(address)
            }
            None => None,
        };

        Ok(DaemonHandle {
            shared,
            threads,
            endpoints,
            web,
            counters,
            path_out: config.path_out,
            summary_out: config.summary_out,
            _context: ctx,
        })
    }
}

/// A running daemon.
pub struct DaemonHandle {
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    endpoints: Endpoints,
    web: Option<std::net::SocketAddr>,
    counters: Arc<PublishCounters>,
    path_out: Option<PathBuf>,
    summary_out: Option<PathBuf>,
    // Dropped after the sockets, which the threads own.
    _context: zmq::Context,
}

/// Asks a daemon to stop, from anywhere (a signal handler's thread).
#[derive(Clone)]
pub struct Stopper(Arc<Shared>);

impl Stopper {
    pub fn stop(&self) {
        self.0.request_stop();
    }
}

impl DaemonHandle {
    /// The endpoints bound, with any `*` port resolved.
    pub fn endpoints(&self) -> &Endpoints {
        &self.endpoints
    }

    /// Where the web gateway listens (`--web`), its port resolved.
    pub fn web_address(&self) -> Option<std::net::SocketAddr> {
        self.web
    }

    /// The status as `get_status` would return it.
    pub fn status(&self) -> Status {
        self.shared.status()
    }

    /// The solution, when there is one.
    pub fn path(&self) -> Option<Path> {
        self.shared.solution().map(|s| s.path.clone())
    }

    /// Asks the daemon to stop; [`DaemonHandle::join`] waits for it.
    pub fn stop(&self) {
        self.shared.request_stop();
    }

    pub fn stopper(&self) -> Stopper {
        Stopper(self.shared.clone())
    }

    /// Whether a stop was asked for (by [`DaemonHandle::stop`] or `shutdown`).
    pub fn stopping(&self) -> bool {
        self.shared.stopping()
    }

    /// Waits up to `timeout` for a stop to be asked for; whether it was.
    pub fn wait_stop(&self, timeout: Duration) -> bool {
        self.shared.wait_stop(timeout)
    }

    /// Stops the daemon if it is not stopping yet, waits for its threads,
    /// writes the path (if solved) and the summary where configured, and
    /// returns the summary.
    pub fn join(mut self) -> Result<Summary, DaemonError> {
        self.shared.request_stop();
        self.join_threads();
        let summary = Summary {
            server: crate::control::SERVER.into(),
            status: self.shared.status(),
            path_waypoints: self.path().map(|p| p.waypoints.len()),
            path_length: self.path().map(|p| p.length),
            solution_time_s: self.path().map(|p| p.time_s),
            path_sources: self.shared.solution().map(|s| tally(&s.sources)),
            raw_path_sources: self.shared.solution().map(|s| tally(&s.raw_sources)),
            feedback_sent: self.shared.feedback_sent.load(Ordering::Relaxed),
            feedback_dropped: self.shared.feedback_dropped.load(Ordering::Relaxed),
            published: self.counters.sent.load(Ordering::Relaxed),
            publish_failed: self.counters.failed.load(Ordering::Relaxed),
            path_file: None,
        };
        let mut summary = summary;
        match (&self.path_out, self.path()) {
            (Some(out), Some(path)) => {
                write_json(out, &path)?;
                tracing::info!(file = %out.display(), "path written");
                summary.path_file = Some(out.clone());
            }
            // An earlier run's path beside this run's summary would be taken
            // for this run's.
            (Some(out), None) if std::fs::symlink_metadata(out).is_ok_and(|m| m.is_file()) => {
                match std::fs::remove_file(out) {
                    Ok(()) => {
                        tracing::info!(file = %out.display(), "no path: an earlier path file removed")
                    }
                    Err(e) => {
                        tracing::warn!(file = %out.display(), error = %e, "cannot remove an earlier path file")
                    }
                }
            }
            _ => {}
        }
        if let Some(out) = &self.summary_out {
            write_json(out, &summary)?;
            tracing::info!(file = %out.display(), "summary written");
        }
        Ok(summary)
    }

    fn join_threads(&mut self) {
        for t in self.threads.drain(..) {
            let name = t.thread().name().unwrap_or("?").to_string();
            if t.join().is_err() {
                tracing::error!(thread = %name, "thread panicked");
            }
        }
    }
}

impl Drop for DaemonHandle {
    fn drop(&mut self) {
        self.shared.request_stop();
        self.join_threads();
    }
}

/// How many of `sources` are of each kind.
pub fn tally(sources: &[hrrtc_core::roadmap::NodeSource]) -> BTreeMap<&'static str, usize> {
    let mut t = BTreeMap::new();
    for s in sources {
        *t.entry(s.as_str()).or_default() += 1;
    }
    t
}

/// What a run did, written as JSON when the daemon stops.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub server: String,
    /// The final status (counters, roadmap size, link, drops).
    pub status: Status,
    pub path_waypoints: Option<usize>,
    pub path_length: Option<f64>,
    /// Planning time until the solution (s).
    pub solution_time_s: Option<f64>,
    /// How many waypoints of the path came from each source, and of the
    /// path before shortcutting (the roadmap's own start–goal path).
    pub path_sources: Option<BTreeMap<&'static str, usize>>,
    pub raw_path_sources: Option<BTreeMap<&'static str, usize>>,
    /// Feedback messages handed to the publisher, and those it had no room for.
    pub feedback_sent: u64,
    pub feedback_dropped: u64,
    /// Messages published, and those the PUB socket refused.
    pub published: u64,
    pub publish_failed: u64,
    /// Where the path was written.
    pub path_file: Option<PathBuf>,
}

fn write_json<T: Serialize>(file: &FsPath, value: &T) -> Result<(), DaemonError> {
    let err = |source| DaemonError::Write {
        path: file.to_path_buf(),
        source,
    };
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| err(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
    hrrtc_core::files::write_atomic(file, (text + "\n").as_bytes()).map_err(err)
}
