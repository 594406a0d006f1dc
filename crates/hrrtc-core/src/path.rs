//! Solution paths and their post-processing by random shortcut (as HPP's
//! RandomShortcut and OMPL's shortcutPath do).

use crate::rng::Rng;
use crate::validation::Validator;
use crate::{Config, Real};

/// A piecewise lerp + slerp path through waypoints.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    pub waypoints: Vec<Config>,
}

impl Path {
    pub fn new(waypoints: Vec<Config>) -> Self {
        Path { waypoints }
    }

    /// Length in the configuration-space metric (metres).
    pub fn length(&self, v: &Validator) -> Real {
        self.waypoints
            .windows(2)
            .map(|w| v.space.distance(&w[0], &w[1]))
            .sum()
    }
}

/// Repeatedly picks two points along the path at random (by length) and, when
/// the straight local path between them is valid, replaces what lies between.
pub fn random_shortcut(path: &Path, v: &Validator, rng: &mut Rng, attempts: usize) -> Path {
    let space = &v.space;
    let mut w = path.waypoints.clone();
    w.dedup_by(|a, b| space.distance(a, b) == 0.0);
    for _ in 0..attempts {
        if w.len() < 3 {
            break;
        }
        let mut cumulative = Vec::with_capacity(w.len());
        let mut total = 0.0;
        cumulative.push(0.0);
        for pair in w.windows(2) {
            total += space.distance(&pair[0], &pair[1]);
            cumulative.push(total);
        }
        if total <= 0.0 {
            break;
        }
        let (mut s1, mut s2) = (rng.uniform() as Real * total, rng.uniform() as Real * total);
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let locate = |s: Real| {
            let i = cumulative
                .partition_point(|&c| c <= s)
                .clamp(1, w.len() - 1)
                - 1;
            let len = cumulative[i + 1] - cumulative[i];
            let t = if len > 0.0 {
                ((s - cumulative[i]) / len).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (i, space.interpolate(&w[i], &w[i + 1], t))
        };
        let ((i, a), (j, b)) = (locate(s1), locate(s2));
        if i == j {
            continue;
        }
        if v.edge_is_valid(&a, &b) {
            let mut next = Vec::with_capacity(w.len());
            next.extend_from_slice(&w[..=i]);
            next.push(a);
            next.push(b);
            next.extend_from_slice(&w[j + 1..]);
            next.dedup_by(|x, y| space.distance(x, y) == 0.0);
            w = next;
        }
    }
    Path::new(w)
}
