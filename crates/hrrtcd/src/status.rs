//! The status (`get_status`, the PUB stream, the summary), put together at
//! any moment from what each thread publishes, without asking the planner
//! (which never waits for the network): the planner's state and counters,
//! the parameters' α and the scene's name from its board, the device
//! counters, the link, the sockets' guard counters and the web gateway's.

use std::sync::Arc;

use hrrtc_link::guard;
use hrrtc_proto::{PlannerState, Status};

use crate::clock::Clock;
use crate::device::DeviceCounts;
use crate::operator::LinkReport;
use crate::planner::View;

pub struct StatusView {
    pub clock: Clock,
    pub planner: View,
    pub device: Arc<DeviceCounts>,
    pub link: Arc<LinkReport>,
    /// The guards' counters of the three sockets (every endpoint is
    /// `tcp://`, behind a guard).
    pub guards: Vec<Arc<guard::Counters>>,
    /// The web gateway's counters (zeros without a gateway).
    pub web: Arc<crate::web::Counters>,
}

impl StatusView {
    /// The status now.
    pub fn status(&self) -> Status {
        let counters = self.planner.progress.counters();
        let device = self.device.get();
        let alpha = self.planner.params.borrow().alpha.get();
        let state = self.planner.progress.state();
        let scene = self.planner.scene.borrow().clone();
        Status {
            t: self.clock.now(),
            state,
            alpha,
            solved: state == PlannerState::Solved,
            link: self.link.link(),
            device_states: device.device_states,
            dropped: device.dropped,
            scene: scene.map(|c| c.scene.name.clone()),
            generation: self.planner.published.generation(),
            connections: guard::total(self.guards.iter().map(|c| &**c)),
            web: self.web.snapshot(),
            ..counters
        }
    }
}
