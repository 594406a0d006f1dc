//! The rows of `hrrtc bench --table contact` (issue 23): contact on
//! several surfaces, the adaptive spread and the adaptive α, against the
//! one-plane sampling of issue 22, with the simulated person.
//!
//! On both paper scenes, α = 0.1: H-RRT-C as hrrtc runs it (every
//! extension on) with the person and with the oracle; issue 22's planner
//! (contact on one plane, the paper's fixed spread and α) with the person,
//! the baseline each row is compared with on the same seeds; and one row
//! per part taken away in turn: the multi-surface settling, the adaptive
//! spread, the adaptive α, the insertion probes, and the three terms of the paper's ellipse
//! (force → area, φ → elongation, motion → direction).

use hrrtc_core::contact::{EllipseParams, Extensions, InteractiveSettings};

use super::lockstep::{Operator, PlannerKind};
use super::scenarios::{hrrtc, Row, PAPER_SCENES};

pub fn rows() -> Vec<Row> {
    PAPER_SCENES.into_iter().flat_map(scene_rows).collect()
}

fn scene_rows(scene: &'static str) -> Vec<Row> {
    let all = Extensions::default();
    let paper = EllipseParams::default();
    let person = |what: &str, extensions: Extensions, ellipse: EllipseParams| {
        let mut r = with(scene, extensions, ellipse, Operator::Person);
        r.label = format!("{scene}: {what}, person");
        r
    };
    let mut oracle = with(scene, all, paper, Operator::Haptic);
    oracle.label = format!("{scene}: H-RRT-C, oracle");
    vec![
        person("H-RRT-C", all, paper),
        oracle,
        person("one plane (issue 22)", Extensions::single_plane(), paper),
        person(
            "without multi-surface",
            Extensions {
                multi_surface: false,
                ..all
            },
            paper,
        ),
        person(
            "without adaptive spread",
            Extensions {
                adaptive_spread: false,
                ..all
            },
            paper,
        ),
        person(
            "without adaptive α",
            Extensions {
                adaptive_alpha: false,
                ..all
            },
            paper,
        ),
        person(
            "without insertion probes",
            Extensions {
                insertion: false,
                ..all
            },
            paper,
        ),
        person(
            "without force → area",
            all,
            EllipseParams {
                use_force: false,
                ..paper
            },
        ),
        person(
            "without φ → elongation",
            all,
            EllipseParams {
                use_phi: false,
                ..paper
            },
        ),
        person(
            "without motion → direction",
            all,
            EllipseParams {
                use_theta: false,
                ..paper
            },
        ),
    ]
}

/// H-RRT-C at α = 0.1 on `scene` with `extensions` and `ellipse`, held by
/// `operator`.
fn with(
    scene: &'static str,
    extensions: Extensions,
    ellipse: EllipseParams,
    operator: Operator,
) -> Row {
    let mut r = hrrtc(scene, 0.1, None);
    if let PlannerKind::Interactive(s) = &mut r.planner {
        *s = InteractiveSettings {
            extensions,
            ellipse,
            ..s.clone()
        };
    }
    r.operator = operator;
    r
}
