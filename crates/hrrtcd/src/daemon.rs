//! Starting and stopping a daemon: [`Daemon::start`] prepares the run (see
//! `prepared`: every check, the scene, the resumed checkpoint), binds the
//! three sockets and the web gateway, and only then starts the threads, each
//! handed what it reads and writes and its end of the stop signal. The
//! [`DaemonHandle`] it returns reads the status, stops the daemon, and on
//! [`DaemonHandle::join`] writes the path and the run summary.

use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use hrrtc_proto::{Path, Status};

use crate::clock::Clock;
use crate::config::{ConfigError, DaemonConfig};
use crate::control::Control;
use crate::device::DeviceThread;
use crate::endpoints::Endpoints;
use crate::error::DaemonError;
use crate::latest::Latest;
use crate::operator::{LinkReport, OperatorThread};
use crate::planner::{Beginning, Board, PlannerThread};
use crate::prepared::{Outputs, PreparedRun};
use crate::publisher::{PublishCounters, Publisher};
use crate::shutdown::{Shutdown, Trigger};
use crate::sockets::Sockets;
use crate::status::StatusView;
use crate::summary::Summary;
use crate::web::{Gateway, GatewayError};

/// Messages waiting for the publisher thread.
const OUTGOING_QUEUE: usize = 1024;
/// Commands waiting for the planner thread.
const ORDERS_QUEUE: usize = 16;

pub struct Daemon;

impl Daemon {
    /// Starts a daemon; it runs until [`DaemonHandle::stop`], a `shutdown`
    /// request, or the handle is dropped.
    pub fn start(config: DaemonConfig) -> Result<DaemonHandle, DaemonError> {
        let mut run = PreparedRun::new(config)?;
        let clock = Clock::start();
        let ctx = zmq::Context::new();
        let sockets = Sockets::bind(&ctx, &run.endpoints, &run.transport)?;
        let web_counters = Arc::<crate::web::Counters>::default();
        let gateway = match run.web.take() {
            Some(w) => Some(
                Gateway::bind(
                    &w.config,
                    &sockets.endpoints,
                    w.security,
                    web_counters.clone(),
                )
                .map_err(gateway_error)?,
            ),
            None => None,
        };
        let (board, view) = crate::planner::board(run.scene.clone(), run.params.clone());
        let status = Arc::new(StatusView {
            clock,
            planner: view,
            device: Arc::default(),
            link: Arc::<LinkReport>::default(),
            guards: sockets.guards(),
            web: web_counters,
        });
        let (trigger, shutdown) = crate::shutdown::signal();
        let mut handle = DaemonHandle {
            trigger,
            shutdown,
            status,
            threads: Vec::new(),
            endpoints: sockets.endpoints.clone(),
            web: gateway.as_ref().map(|g| g.address),
            counters: Arc::default(),
            outputs: Outputs {
                path: run.outputs.path.take(),
                summary: run.outputs.summary.take(),
            },
            _context: ctx,
        };
        // On an error from here on, dropping the handle stops and joins the
        // threads already started.
        handle.spawn(run, sockets, board)?;
        if let Some(g) = gateway {
            let threads = g.spawn(&handle.shutdown).map_err(DaemonError::Thread)?;
            handle.threads.extend(threads);
        }
        Ok(handle)
    }
}

/// The web gateway's errors as `Daemon::start` has always reported them.
fn gateway_error(e: GatewayError) -> DaemonError {
    match e {
        GatewayError::Listen { listen, why } => {
            DaemonError::Config(ConfigError::WebListen { listen, why })
        }
        GatewayError::Io(e) => DaemonError::Thread(e),
        GatewayError::Link(e) => DaemonError::Link(e),
    }
}

/// A running daemon.
pub struct DaemonHandle {
    trigger: Trigger,
    shutdown: Shutdown,
    status: Arc<StatusView>,
    threads: Vec<JoinHandle<()>>,
    endpoints: Endpoints,
    web: Option<SocketAddr>,
    counters: Arc<PublishCounters>,
    outputs: Outputs,
    // Dropped after the sockets, which the threads own.
    _context: zmq::Context,
}

/// Asks a daemon to stop, from anywhere (a signal handler's thread).
#[derive(Clone)]
pub struct Stopper(Trigger);

impl Stopper {
    pub fn stop(&self) {
        self.0.fire();
    }
}

impl DaemonHandle {
    /// Starts the daemon's threads, in the order they are joined: the
    /// planner before the checkpoint thread, whose last checkpoint it hands
    /// over as it stops.
    fn spawn(
        &mut self,
        run: PreparedRun,
        sockets: Sockets,
        board: Board,
    ) -> Result<(), DaemonError> {
        let Sockets {
            device,
            publish,
            control,
            ..
        } = sockets;
        let view = self.status.planner.clone();
        let arrivals = Arc::new(Latest::default());
        let operator_states = Arc::new(Latest::default());
        let (out, outgoing) = crossbeam_channel::bounded(OUTGOING_QUEUE);
        let (orders_in, orders) = crossbeam_channel::bounded(ORDERS_QUEUE);
        let device = DeviceThread {
            socket: device,
            counts: self.status.device.clone(),
            scene: view.scene.clone(),
            out: arrivals.clone(),
            shutdown: self.shutdown.clone(),
        };
        self.start_thread("hrrtcd-device", move || device.run())?;
        let operator = OperatorThread {
            clock: self.status.clock,
            report: self.status.link.clone(),
            input: arrivals,
            planner: operator_states.clone(),
            out: out.clone(),
            scene: view.scene.clone(),
            params: view.params.clone(),
            progress: view.progress.clone(),
            solution: view.solution.clone(),
            guidance: run.guidance,
            stale_after: run.stale_after,
            shutdown: self.shutdown.clone(),
        };
        self.start_thread("hrrtcd-operator", move || operator.run())?;
        // The checkpoint thread starts with the resumed run as run 0.
        let (checkpointer, checkpoint_thread) = match run.checkpoint {
            Some(plan) => {
                let (c, thread) =
                    crate::checkpoint::spawn(plan.path, plan.every, plan.resumed.map(|c| (0, c)))
                        .map_err(DaemonError::Thread)?;
                (Some(c), Some(thread))
            }
            None => (None, None),
        };
        let planner = PlannerThread {
            board,
            shutdown: self.shutdown.clone(),
            orders,
            operator: operator_states,
            out,
            max_nodes: run.max_nodes,
            checkpoint: checkpointer,
        };
        let beginning = Beginning {
            scene: run.scene,
            params: run.params,
            start: run.start,
            resumed: run.resumed,
        };
        let planner = self.start_thread("hrrtcd-planner", move || planner.run(beginning));
        // Joined after the planner, whose last checkpoint it writes.
        self.threads.extend(checkpoint_thread);
        planner?;
        let publisher = Publisher {
            socket: publish,
            status: self.status.clone(),
            input: outgoing,
            shutdown: self.shutdown.clone(),
            status_every: run.status_every,
            counters: self.counters.clone(),
        };
        self.start_thread("hrrtcd-publisher", move || publisher.run())?;
        let control = Control {
            socket: control,
            status: self.status.clone(),
            planner: orders_in,
            scene_dir: run.scene_dir,
            stop: self.trigger.clone(),
            shutdown: self.shutdown.clone(),
        };
        self.start_thread("hrrtcd-control", move || control.run())
    }

    fn start_thread(
        &mut self,
        name: &str,
        f: impl FnOnce() + Send + 'static,
    ) -> Result<(), DaemonError> {
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(f)
            .map_err(DaemonError::Thread)?;
        self.threads.push(thread);
        Ok(())
    }

    /// The endpoints bound, with any `*` port resolved.
    pub fn endpoints(&self) -> &Endpoints {
        &self.endpoints
    }

    /// Where the web gateway listens (`--web`), its port resolved.
    pub fn web_address(&self) -> Option<SocketAddr> {
        self.web
    }

    /// The status as `get_status` would return it.
    pub fn status(&self) -> Status {
        self.status.status()
    }

    /// The solution, when there is one.
    pub fn path(&self) -> Option<Path> {
        let solution = self.status.planner.solution.borrow().clone();
        solution.map(|s| s.path.clone())
    }

    /// Asks the daemon to stop; [`DaemonHandle::join`] waits for it.
    pub fn stop(&self) {
        self.trigger.fire();
    }

    pub fn stopper(&self) -> Stopper {
        Stopper(self.trigger.clone())
    }

    /// Whether a stop was asked for (by [`DaemonHandle::stop`] or `shutdown`).
    pub fn stopping(&self) -> bool {
        self.shutdown.fired()
    }

    /// Waits up to `timeout` for a stop to be asked for; whether it was.
    pub fn wait_stop(&self, timeout: Duration) -> bool {
        self.shutdown.wait(timeout)
    }

    /// Stops the daemon if it is not stopping yet, waits for its threads,
    /// writes the path (if solved) and the summary where configured, and
    /// returns the summary.
    pub fn join(mut self) -> Result<Summary, DaemonError> {
        self.trigger.fire();
        self.join_threads();
        let solution = self.status.planner.solution.borrow().clone();
        let summary = Summary::of(
            self.status.status(),
            solution.as_deref(),
            &self.status.link,
            &self.counters,
        );
        summary.write(&self.outputs, solution.as_ref().map(|s| &s.path))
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
        self.trigger.fire();
        self.join_threads();
    }
}
