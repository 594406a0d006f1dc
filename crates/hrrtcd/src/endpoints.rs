//! The three endpoints the daemon binds, and the protocol's defaults.

use serde::{Deserialize, Serialize};

/// The three endpoints the daemon binds. A port of `*` (e.g.
/// `tcp://127.0.0.1:*`) binds a free port; [`crate::DaemonHandle::endpoints`]
/// then tells which.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Endpoints {
    /// SUB: device states in.
    pub device: String,
    /// PUB: feedback, status, roadmap deltas and the path out.
    pub publish: String,
    /// ROUTER (answering as REP does): control requests.
    pub control: String,
}

impl Default for Endpoints {
    fn default() -> Self {
        Endpoints {
            device: hrrtc_proto::DEVICE_ENDPOINT.into(),
            publish: hrrtc_proto::PUBLISH_ENDPOINT.into(),
            control: hrrtc_proto::CONTROL_ENDPOINT.into(),
        }
    }
}

impl Endpoints {
    /// Three free ports on the loopback interface, as tests and embedded
    /// daemons want.
    pub fn loopback_any_port() -> Self {
        let any = || "tcp://127.0.0.1:*".to_string();
        Endpoints {
            device: any(),
            publish: any(),
            control: any(),
        }
    }
}
