//! Where a guarded socket is reached: `tcp://` endpoints read as libzmq
//! reads them, and the private directory of the `ipc://` endpoint that
//! libzmq and the guard share.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::GuardError;

/// A directory only this user can enter, for the `ipc://` endpoint libzmq
/// and the guard share (a peer on this host cannot go round the guard).
pub(crate) struct PrivateDir(PathBuf);

impl PrivateDir {
    pub(crate) fn new() -> Result<PrivateDir, GuardError> {
        use std::os::unix::fs::DirBuilderExt;
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let base = std::env::temp_dir();
        for _ in 0..100 {
            let n = NEXT.fetch_add(1, Ordering::Relaxed);
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.subsec_nanos())
                .unwrap_or(0);
            let dir = base.join(format!("hrrtc-{}-{n}-{nanos:08x}", std::process::id()));
            match std::fs::DirBuilder::new().mode(0o700).create(&dir) {
                Ok(()) => return Ok(PrivateDir(dir)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(source) => {
                    return Err(GuardError::Io {
                        what: "cannot create",
                        at: dir.display().to_string(),
                        source,
                    })
                }
            }
        }
        Err(GuardError::Endpoint {
            endpoint: base.display().to_string(),
            reason: "no free name for a private directory".into(),
        })
    }

    pub(crate) fn socket(&self) -> PathBuf {
        self.0.join("zmq")
    }
}

impl Drop for PrivateDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The host and port of a `tcp://host:port` endpoint; `*` stands for every
/// address as host and for any free port as port, as in libzmq.
pub(crate) fn tcp_host_port(endpoint: &str) -> Result<(String, u16), GuardError> {
    let bad = |reason: &str| GuardError::Endpoint {
        endpoint: endpoint.to_string(),
        reason: reason.to_string(),
    };
    let rest = endpoint
        .strip_prefix("tcp://")
        .ok_or_else(|| bad("not a tcp:// endpoint"))?;
    if rest.contains(';') {
        return Err(bad("a source address (`src;dst`) is not supported"));
    }
    let (host, port) = rest
        .rsplit_once(':')
        .ok_or_else(|| bad("expected tcp://host:port"))?;
    let port = match port {
        "*" | "0" => 0,
        p => p
            .parse::<u16>()
            .ok()
            .filter(|&p| p != 0)
            .ok_or_else(|| bad("the port is not a number from 1 to 65535"))?,
    };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        return Err(bad("no host"));
    }
    let host = if host == "*" { "0.0.0.0" } else { host };
    Ok((host.to_string(), port))
}

pub(crate) fn endpoint_of(addr: SocketAddr) -> String {
    format!("tcp://{addr}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_read_as_libzmq_reads_them() {
        assert_eq!(
            tcp_host_port("tcp://127.0.0.1:5555").unwrap(),
            ("127.0.0.1".into(), 5555)
        );
        assert_eq!(tcp_host_port("tcp://*:*").unwrap(), ("0.0.0.0".into(), 0));
        assert_eq!(tcp_host_port("tcp://[::1]:7").unwrap(), ("::1".into(), 7));
        assert_eq!(
            tcp_host_port("tcp://hrrtcd:5556").unwrap(),
            ("hrrtcd".into(), 5556)
        );
        for bad in [
            "ipc:///tmp/x",
            "tcp://127.0.0.1",
            "tcp://:5",
            "tcp://a:70000",
            "tcp://a;b:5",
        ] {
            assert!(tcp_host_port(bad).is_err(), "{bad}");
        }
    }
}
