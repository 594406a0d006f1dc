//! The two attacks that made libzmq abort the daemon ("out of memory" in
//! `yqueue.hpp` and `generic_mtrie_impl.hpp`): an endless multipart message
//! on each socket, and a flood of distinct 16-KiB subscriptions on the
//! publish socket. The daemon runs in this process, so an abort fails the
//! test; besides, the process may grow by at most 64 MB, the connections
//! must be closed and counted, and the daemon must keep planning and
//! answering.

mod common;

use std::net::TcpStream;
use std::time::Duration;

use common::{wait_until, Control};
use hrrtc_link::attack;
use hrrtc_proto::Command;

const LONG: Duration = Duration::from_secs(20);
/// What the attacker sends in all, per socket and attack: libzmq grew by
/// about 537 MB per 16 MiB of empty MORE frames before it aborted.
const BUDGET: u64 = 64 << 20;
const MAX_GROWTH: u64 = 64 << 20;

fn still_serving(control: &mut Control, what: &str) {
    let before = control.status().iterations;
    assert!(
        wait_until(LONG, || control.status().iterations > before),
        "planning stalled after {what}"
    );
    assert!(matches!(
        control.ok(Command::Hello {
            client: what.into()
        }),
        hrrtc_proto::Response::Hello(_)
    ));
}

/// Connects again and again, sending `attack` on each connection, until
/// `BUDGET` bytes are sent; with `must_close`, the daemon must close every
/// connection.
fn attack_until_budget(
    port: u16,
    kind: &str,
    must_close: bool,
    attack: impl Fn(&mut TcpStream) -> attack::Sent,
) -> u64 {
    let mut total = 0;
    let mut closed = 0;
    let mut connections = 0;
    while total < BUDGET {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        assert!(attack::handshake(&mut s, kind), "handshake on {port}");
        let sent = attack(&mut s);
        assert!(
            sent.closed || !must_close,
            "port {port}: a connection took {} bytes and stayed open",
            sent.bytes
        );
        total += sent.bytes.max(1);
        connections += 1;
        closed += u64::from(sent.closed);
    }
    eprintln!("port {port} ({kind} peer): {total} bytes over {connections} connections");
    closed
}

#[test]
fn endless_messages_and_subscription_floods_are_cut_off() {
    // Attacking connections follow each other faster than a closed one's
    // slot is given back: room for a few on the device socket.
    common::logs();
    let daemon = hrrtcd::Daemon::start(hrrtcd::config::DaemonConfig {
        max_devices: 8,
        ..common::config(Some("narrow_tunnels"), true)
    })
    .expect("daemon starts");
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    still_serving(&mut control, "start");
    let rss_before = attack::rss();

    let sockets = [
        (common::port(&e.device), "PUB"),
        (common::port(&e.publish), "SUB"),
        (common::port(&e.control), "REQ"),
    ];
    let mut cut = 0;
    for &(port, kind) in &sockets {
        cut += attack_until_budget(port, kind, true, |s| attack::endless_message(s, BUDGET));
        still_serving(&mut control, "an endless message");
    }
    // Only the publish socket reads subscriptions; to the others these are
    // ordinary 16-KiB messages, which their queues bound.
    for &(port, kind) in &sockets {
        cut += attack_until_budget(port, kind, kind == "SUB", |s| {
            attack::subscription_flood(s, 16 * 1024, (BUDGET / (16 * 1024)) as usize)
        });
        still_serving(&mut control, "a subscription flood");
    }

    let grown = attack::rss().saturating_sub(rss_before);
    eprintln!("resident set grew by {:.1} MB", grown as f64 / 1e6);
    assert!(
        grown <= MAX_GROWTH,
        "the process grew by {grown} bytes under attack"
    );
    // Each closed connection is counted once, for the rule it broke: too
    // many frames in a message, or (on the publish socket, where every
    // message is a subscription, and a multipart one is refused) the
    // subscription rules. The count lands just after the close.
    let counted = |c: &hrrtc_proto::Connections| c.message_parts + c.subscriptions;
    assert!(
        wait_until(LONG, || counted(&control.status().connections) == cut),
        "{cut} connections closed, counted: {:?}",
        control.status().connections
    );
    let c = control.status().connections;
    eprintln!("{c:?}");
    assert!(c.message_parts > 0 && c.subscriptions > 0, "{c:?}");
    assert_eq!(c.cut(), cut, "no other rule broken: {c:?}");
    daemon.join().unwrap();
}
