//! One device owns the link: while the first device is connected, a second
//! one is refused (and counted), and the daemon never guides its pose. When
//! the owner leaves, the next device takes the link.

mod common;

use std::time::Duration;

use common::{wait_until, Control, Device};
use hrrtc_proto::Event;

const LONG: Duration = Duration::from_secs(20);
/// The intruder numbers its states from here, so any answer to it shows.
const INTRUDER_SEQ: u64 = 1_000_000;

#[test]
fn the_first_device_owns_the_link_until_it_leaves() {
    let daemon = common::start(Some("wall_hole"), true);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["feedback"]);

    let mut owner = Device::new(&ctx, &e.device);
    assert!(wait_until(LONG, || {
        owner.send([-0.35, -0.25, -0.2]);
        std::thread::sleep(Duration::from_millis(4));
        control.status().device_states > 0
    }));

    let mut intruder = Device::new(&ctx, &e.device);
    intruder.seq = INTRUDER_SEQ;
    let refused_before = control.status().connections.refused;
    assert!(
        wait_until(LONG, || {
            owner.send([-0.35, -0.25, -0.2]);
            intruder.send([-0.3, -0.2, -0.1]);
            std::thread::sleep(Duration::from_millis(4));
            control.status().connections.refused > refused_before + 2
        }),
        "the intruder was not refused: {:?}",
        control.status().connections
    );
    // Both keep sending for a while; every answer is the owner's.
    let mut stream = Vec::new();
    let until = std::time::Instant::now() + Duration::from_secs(2);
    while std::time::Instant::now() < until {
        owner.send([-0.35, -0.25, -0.2]);
        intruder.send([-0.3, -0.2, -0.1]);
        std::thread::sleep(Duration::from_millis(4));
        while let Some(event) = common::next_event_now(&watch) {
            if let Event::Feedback(f) = event {
                stream.push(f.device_seq);
            }
        }
    }
    assert!(
        stream.len() > 50,
        "feedback for the owner: {}",
        stream.len()
    );
    assert!(
        stream.iter().all(|&s| s < INTRUDER_SEQ),
        "the daemon guided the intruder"
    );

    // The owner leaves; the intruder's next reconnection takes the link.
    drop(owner);
    assert!(
        wait_until(LONG, || {
            intruder.send([-0.3, -0.2, -0.1]);
            matches!(common::next_event_now(&watch), Some(Event::Feedback(f)) if f.device_seq >= INTRUDER_SEQ)
        }),
        "the second device never got the link"
    );
    daemon.join().unwrap();
}
