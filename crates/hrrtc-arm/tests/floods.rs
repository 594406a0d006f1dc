//! A hostile daemon against the arm: on the publish endpoint (which the
//! arm's SUB connects to) it sends one endless multipart message per
//! connection; on the device endpoint (the arm's PUB) it floods distinct
//! 16-KiB subscriptions. libzmq alone aborted the arm with "out of memory".
//! Here the arm runs in this process: it must cut every such connection,
//! count it, grow by at most 64 MB, and keep its servo loop running.

use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use hrrtc_arm::net::{NetArm, NetConfig};
use hrrtc_arm::operator::StillOperator;
use hrrtc_arm::servo::ServoConfig;
use hrrtc_arm::{ArmParams, ArmWorld, VirtualArm};
use hrrtc_core::scene::Scene;
use hrrtc_link::attack;
use hrrtc_link::testing::wait_until;

const BUDGET: u64 = 64 << 20;
const MAX_GROWTH: u64 = 64 << 20;

struct Hostile {
    endpoint: String,
    /// Connections the arm closed, and bytes sent on them.
    closed: Arc<AtomicU64>,
    bytes: Arc<AtomicU64>,
    thread: std::thread::JoinHandle<()>,
}

/// Accepts the arm's connections on a fresh port, acts as a `kind` socket
/// and runs `attack` on each, until `BUDGET` bytes are sent or `stop`.
fn hostile(
    kind: &'static str,
    stop: Arc<AtomicBool>,
    attack: fn(&mut TcpStream) -> attack::Sent,
) -> Hostile {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    listener.set_nonblocking(true).unwrap();
    let endpoint = format!("tcp://{}", listener.local_addr().unwrap());
    let closed = Arc::new(AtomicU64::new(0));
    let bytes = Arc::new(AtomicU64::new(0));
    let (c, b) = (closed.clone(), bytes.clone());
    let thread = std::thread::spawn(move || {
        while !stop.load(Ordering::Acquire) && b.load(Ordering::Relaxed) < BUDGET {
            let mut s = match listener.accept() {
                Ok((s, _)) => s,
                Err(_) => {
                    std::thread::sleep(Duration::from_millis(5));
                    continue;
                }
            };
            s.set_nonblocking(false).unwrap();
            if !attack::handshake(&mut s, kind) {
                continue;
            }
            let sent = attack(&mut s);
            b.fetch_add(sent.bytes, Ordering::Relaxed);
            c.fetch_add(u64::from(sent.closed), Ordering::Relaxed);
            assert!(
                sent.closed,
                "the arm kept a connection after {} bytes",
                sent.bytes
            );
        }
    });
    Hostile {
        endpoint,
        closed,
        bytes,
        thread,
    }
}

#[test]
fn a_hostile_daemon_cannot_grow_the_arm() {
    hrrtc_link::logging::init_for_tests();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene = Scene::load(root.join("scenes/free.toml")).unwrap();
    let world = Arc::new(ArmWorld::with_resolution(&scene, 0.01, 0.02).unwrap());
    let arm = VirtualArm::new(world, ArmParams::for_scene(&scene), scene.start).unwrap();

    let stop = Arc::new(AtomicBool::new(false));
    let rss_before = attack::rss();
    // The arm's PUB reads subscriptions from the daemon's SUB.
    let subs = hostile("SUB", stop.clone(), |s| {
        attack::subscription_flood(s, 16 * 1024, (BUDGET / (16 * 1024)) as usize)
    });
    // The arm's SUB reads messages from the daemon's PUB.
    let endless = hostile("PUB", stop.clone(), |s| attack::endless_message(s, BUDGET));
    let link = NetArm::spawn(
        arm,
        Box::new(StillOperator::default()),
        ServoConfig::default(),
        NetConfig::for_endpoints(&subs.endpoint, &endless.endpoint),
    )
    .unwrap();

    let done = wait_until(Duration::from_secs(60), || {
        subs.bytes.load(Ordering::Relaxed) >= BUDGET
            && endless.bytes.load(Ordering::Relaxed) >= BUDGET
    });
    stop.store(true, Ordering::Release);
    let cut = subs.closed.load(Ordering::Relaxed) + endless.closed.load(Ordering::Relaxed);
    assert!(
        done,
        "the attack stalled: {} and {} bytes sent",
        subs.bytes.load(Ordering::Relaxed),
        endless.bytes.load(Ordering::Relaxed)
    );
    subs.thread.join().unwrap();
    endless.thread.join().unwrap();

    let grown = attack::rss().saturating_sub(rss_before);
    eprintln!(
        "{cut} connections cut; resident set grew by {:.1} MB",
        grown as f64 / 1e6
    );
    assert!(grown <= MAX_GROWTH, "the arm grew by {grown} bytes");
    assert!(
        wait_until(Duration::from_secs(10), || {
            let c = link.stats().connections;
            c.subscriptions + c.message_parts == cut
        }),
        "{cut} cut, counted {:?}",
        link.stats().connections
    );
    let c = link.stats().connections;
    assert!(c.subscriptions > 0 && c.message_parts > 0, "{c:?}");
    assert!(!link.is_finished(), "the servo loop ended under attack");
    let report = link.stop();
    assert!(report.stats.queued > 0, "the servo loop never published");
}
