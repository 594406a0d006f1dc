//! Where the daemon is: the endpoints, rate, queue and security the arm
//! connects with, and the protocol's default ports.

use std::time::Duration;

/// Where the daemon is and how the arm talks to it.
#[derive(Clone, Debug)]
pub struct NetConfig {
    /// The daemon's device endpoint (its SUB socket): states go here.
    pub device: String,
    /// The daemon's publish endpoint (its PUB socket): feedback comes from here.
    pub feedback: String,
    /// Device states per second, at most the servo rate; rounded to a whole
    /// number of servo ticks per state.
    pub rate_hz: f64,
    /// States waiting between the servo thread and the publisher.
    pub queue: usize,
    /// No feedback for this long → no guidance is added.
    pub feedback_timeout: Duration,
    /// NULL, or CURVE with the arm's keys and the daemon's public key.
    pub security: hrrtc_link::guard::Security,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            device: hrrtc_proto::DEVICE_ENDPOINT.into(),
            feedback: hrrtc_proto::PUBLISH_ENDPOINT.into(),
            rate_hz: hrrtc_proto::DEVICE_RATE_HZ,
            // 64 states: a quarter of a second at 250 Hz. The publisher only
            // falls that far behind if it is starved of CPU, and then fresh
            // states matter more than complete ones.
            queue: 64,
            feedback_timeout: Duration::from_secs_f64(hrrtc_proto::LINK_STALE_AFTER_S),
            security: hrrtc_link::guard::Security::Null,
        }
    }
}

impl NetConfig {
    /// The daemon on `host` at the protocol's default ports.
    pub fn for_host(host: &str) -> NetConfig {
        let (device, feedback, _) = default_ports();
        NetConfig::for_ports(host, device, feedback)
    }

    /// The daemon's device and publish endpoints as it bound them (an
    /// embedded daemon on free ports).
    pub fn for_endpoints(device: &str, feedback: &str) -> NetConfig {
        NetConfig {
            device: device.into(),
            feedback: feedback.into(),
            ..NetConfig::default()
        }
    }

    /// The daemon on `host` with its device and publish sockets at these ports.
    pub fn for_ports(host: &str, device_port: u16, feedback_port: u16) -> NetConfig {
        NetConfig {
            device: tcp_endpoint(host, device_port),
            feedback: tcp_endpoint(host, feedback_port),
            ..NetConfig::default()
        }
    }
}

/// The ports of the protocol's default endpoints: device, publish, control.
pub fn default_ports() -> (u16, u16, u16) {
    let port = |e: &str| {
        e.rsplit(':')
            .next()
            .and_then(|p| p.parse().ok())
            .unwrap_or(0)
    };
    (
        port(hrrtc_proto::DEVICE_ENDPOINT),
        port(hrrtc_proto::PUBLISH_ENDPOINT),
        port(hrrtc_proto::CONTROL_ENDPOINT),
    )
}

/// `tcp://host:port`, with an IPv6 address put in brackets.
pub fn tcp_endpoint(host: &str, port: u16) -> String {
    if host.contains(':') && !host.starts_with('[') {
        format!("tcp://[{host}]:{port}")
    } else {
        format!("tcp://{host}:{port}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_from_a_host_and_the_default_ports() {
        assert_eq!(default_ports(), (5560, 5561, 5562));
        let c = NetConfig::for_host("10.0.0.2");
        assert_eq!(c.device, "tcp://10.0.0.2:5560");
        assert_eq!(c.feedback, "tcp://10.0.0.2:5561");
        assert_eq!(tcp_endpoint("::1", 7), "tcp://[::1]:7");
        assert_eq!(tcp_endpoint("[::1]", 7), "tcp://[::1]:7");
    }
}
