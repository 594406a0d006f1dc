//! The rows of `hrrtc bench --table passage` (issue 22): does the planner
//! turn the simulated person's passage into a path, and which of hrrtc's
//! extensions of Algorithm 2 does it.
//!
//! On both paper scenes, α = 0.1: H-RRT-C as hrrtc runs it with the
//! person and with the oracle; one row per extension taken away (each on
//! the same seeds, so each is compared with the first row); the paper's
//! Algorithm 2 on the sunk proxy, which is hrrtc before issue 22; and the
//! oracle rows that weigh the random share in contact (`ContactShare`:
//! α by default, 0.1 here, against fixed shares).

use hrrtc_core::contact::{Alpha, ContactShare, Extensions, InteractiveSettings};
use hrrtc_core::projection::ProjectionMode;

use super::lockstep::{Operator, PlannerKind};
use super::scenarios::{hrrtc, Row, PAPER_SCENES};

/// The shares of random iterations in contact the oracle rows try, beside
/// the default's.
const CONTACT_SHARES: [f64; 3] = [0.0, 0.25, 0.5];

pub fn rows() -> Vec<Row> {
    PAPER_SCENES.into_iter().flat_map(scene_rows).collect()
}

fn scene_rows(scene: &'static str) -> Vec<Row> {
    let default = Extensions::default();
    let person = |what: &str, extensions: Extensions, sunk: bool| {
        let mut r = with(scene, extensions, Operator::Person);
        r.label = format!("{scene}: {what}, person");
        r.sunk_proxy = sunk;
        r
    };
    let mut rows = vec![
        person("H-RRT-C", default, false),
        {
            let mut r = with(scene, default, Operator::Haptic);
            r.label = format!("{scene}: H-RRT-C, oracle");
            r
        },
        person(
            "paper's Algorithm 2 on the sunk proxy",
            Extensions::paper(),
            true,
        ),
        person(
            "without projection",
            Extensions {
                projection: ProjectionMode::Off,
                ..default
            },
            false,
        ),
        person(
            "translation-only projection",
            Extensions {
                projection: ProjectionMode::Translation,
                ..default
            },
            false,
        ),
        person(
            "without greedy connection",
            Extensions {
                greedy_neighbors: None,
                ..default
            },
            false,
        ),
        person(
            "without random share in contact",
            Extensions {
                contact_share: ContactShare::None,
                ..default
            },
            false,
        ),
        person("on the sunk proxy", default, true),
    ];
    for share in CONTACT_SHARES {
        let extensions = Extensions {
            contact_share: ContactShare::Fixed(Alpha::new(share).expect("a share in [0, 1]")),
            ..default
        };
        let mut r = with(scene, extensions, Operator::Haptic);
        r.label = format!("{scene}: random share {share} in contact, oracle");
        rows.push(r);
    }
    rows
}

/// H-RRT-C at α = 0.1 on `scene` with `extensions`, held by `operator`.
fn with(scene: &'static str, extensions: Extensions, operator: Operator) -> Row {
    let mut r = hrrtc(scene, 0.1, None);
    if let PlannerKind::Interactive(s) = &mut r.planner {
        *s = InteractiveSettings {
            extensions,
            ..s.clone()
        };
    }
    r.operator = operator;
    r
}
