//! Edge (local path) validation that cannot tunnel.
//!
//! An edge is the lerp + slerp motion between two configurations. Along it no
//! point of the part travels farther than `ConfigSpace::distance` (translation
//! plus radius × angle, see `space`), so checking configurations spaced at most
//! δ apart in that metric means no point of the part moves more than δ between
//! two checks. Every obstacle is moreover grown by δ/2 (boxes into larger
//! boxes, meshes exactly: see `CollisionWorld::inflated`), which makes an
//! accepted edge free of the true obstacles at every instant, not only at
//! the checked ones, whatever their thickness.

use std::cell::Cell;

use crate::geometry::collision::CollisionWorld;
use crate::scene::Scene;
use crate::space::ConfigSpace;
use crate::{Config, Real};

/// The default edge-validation step δ (metres).
pub const DEFAULT_RESOLUTION: Real = 0.005;

/// Validity of configurations and edges, counting every configuration it
/// checks (the `collision_checks` of the reports, as OMPL counts state checks).
pub struct Validator {
    /// The space whose motions (lerp + slerp) and metric edges follow.
    pub space: ConfigSpace,
    /// The obstacles grown by the safety margin δ/2.
    pub world: CollisionWorld,
    pub resolution: Real,
    checks: Cell<u64>,
}

/// How far along an edge the motion stays valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EdgeCheck {
    /// The whole edge is free.
    Valid,
    /// Free up to `t` (the last checked free parameter; 0 when the first step
    /// collides), `t` in [0, 1).
    Blocked { t: Real },
}

impl Validator {
    /// Validity in `world` (the state validity checker) of configurations
    /// and of motions in `space`; `resolution` is δ, which must be positive.
    pub fn new(world: &CollisionWorld, space: ConfigSpace, resolution: Real) -> Self {
        assert!(
            resolution > 0.0,
            "the edge-validation step must be positive"
        );
        Validator {
            world: world.inflated(resolution / 2.0),
            space,
            resolution,
            checks: Cell::new(0),
        }
    }

    /// The validator of a scene's obstacles and space.
    pub fn for_scene(scene: &Scene, resolution: Real) -> Self {
        Validator::new(&scene.world, scene.space.clone(), resolution)
    }

    /// The obstacle that makes `q` invalid, by name, if any.
    pub fn blocking_obstacle(&self, q: &Config) -> Option<&str> {
        self.world
            .first_collision(q)
            .map(|i| self.world.obstacles[i].name.as_str())
    }

    pub fn checks(&self) -> u64 {
        self.checks.get()
    }

    /// Sets the count, for a run put back from a checkpoint.
    pub fn set_checks(&self, n: u64) {
        self.checks.set(n);
    }

    pub fn is_free(&self, q: &Config) -> bool {
        self.checks.set(self.checks.get() + 1);
        self.world.is_free(q)
    }

    /// Checks the edge from `a` (assumed free, as every roadmap node is) to
    /// `b`, walking from `a` so that a blocked edge reports how far it got.
    pub fn check_edge(&self, a: &Config, b: &Config) -> EdgeCheck {
        let steps = self.steps(a, b);
        let mut last_free = 0.0;
        for i in 1..=steps {
            let t = i as Real / steps as Real;
            if !self.is_free(&self.space.interpolate(a, b, t)) {
                return EdgeCheck::Blocked { t: last_free };
            }
            last_free = t;
        }
        EdgeCheck::Valid
    }

    pub fn edge_is_valid(&self, a: &Config, b: &Config) -> bool {
        self.check_edge(a, b) == EdgeCheck::Valid
    }

    /// Number of sub-motions so that each moves every point by at most δ.
    pub fn steps(&self, a: &Config, b: &Config) -> usize {
        let d = self.space.distance(a, b);
        ((d / self.resolution).ceil() as usize).max(1)
    }
}
