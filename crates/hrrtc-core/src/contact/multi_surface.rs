//! Multi-surface contact sampling (the paper's future work, section VI:
//! "plan on several surfaces at once, to move at the contact of complex
//! surfaces"): the settling of a contact sample that keeps every surface
//! the part touches, not only the plane of the first one.
//!
//! The one-plane shooter lifts or lowers the sample along n_c only, so a
//! sample that a side wall penetrates is lost, and one beyond a curved
//! surface's tangent plane floats. Here, from the sample placed on the
//! plane as before (its displacement in the plane already stripped of the
//! directions the other touched walls constrain, [`Touched::free_part`]):
//!
//! 1. a sample that is not free is projected onto the free space, out of
//!    every wall at once ([`Projector`]: slid and turned, at most 1 cm and
//!    10°);
//! 2. a free sample that is farther than the contact band from every
//!    obstacle is dropped along −n_c by conservative advancement: by its
//!    distance to the nearest obstacle less the band's middle, which no
//!    point of the part can cross, until it is in the band (a curved
//!    surface, a hole's mouth below the plane);
//! 3. it must still be near every surface of the touched set, within the
//!    contact band plus [`KEEP_SLACK`]; otherwise it left the passage the
//!    operator is in and is rejected as floating.
//!
//! Being in the band means being within it of some obstacle: no face has
//! to face n_c (on a ridge both faces are 45° from the bisector).

use super::operator::DEFAULT_CONTACT_THRESHOLD;
use super::touched::Touched;
use crate::geometry::collision::CollisionWorld;
use crate::na::{Translation3, Unit, Vector3};
use crate::projection::{ProjectionMode, Projector};
use crate::validation::Validator;
use crate::{Config, Real};

/// Conservative advancement steps of the drop.
const DROP_STEPS: usize = 6;
/// The drop looks this far for a surface (metres).
pub const DROP_REACH: Real = 0.05;
/// A sample keeps a touched surface within the contact band plus this
/// (metres): the contact threshold, so a wall that was touched stays one.
pub const KEEP_SLACK: Real = DEFAULT_CONTACT_THRESHOLD;

/// Why a sample could not be settled (the shooter counts each as its
/// `Rejection` of the same name).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unsettled {
    /// The reference point leaves the workspace bounds.
    OutOfBounds,
    /// The projection could not free it.
    Penetrating,
    /// Nothing within the drop's reach, or a touched surface lost.
    Floating,
}

/// The multi-surface settling of one scene, prepared once per planner.
#[derive(Clone)]
pub struct MultiSurface {
    world: CollisionWorld,
    projector: Projector,
    /// δ/2 and the band's width beyond it (metres).
    margin: Real,
    tolerance: Real,
}

impl MultiSurface {
    /// For the part and obstacles of `world`, samples the validator with
    /// margin `margin` (δ/2) accepts, a band `tolerance` wide beyond it, a
    /// part of radius `radius`.
    pub fn new(world: &CollisionWorld, margin: Real, tolerance: Real, radius: Real) -> Self {
        MultiSurface {
            world: world.clone(),
            projector: Projector::new(world, margin, radius, ProjectionMode::Full),
            margin,
            tolerance,
        }
    }

    /// `q`, placed on the contact plane of normal `n` in the band's middle,
    /// settled into the band against every obstacle, keeping `touched`.
    pub fn settle(
        &self,
        q: Config,
        n: &Unit<Vector3<Real>>,
        touched: &Touched,
        validator: &Validator,
    ) -> Result<Config, Unsettled> {
        let space = &validator.space;
        if !space.contains(&q) {
            return Err(Unsettled::OutOfBounds);
        }
        // The projection returns free configurations only.
        let q = if validator.is_free(&q) {
            q
        } else {
            self.projector
                .project(&q, validator)
                .map_err(|_| Unsettled::Penetrating)?
                .config
        };
        let (q, dropped) = self.drop(q, n)?;
        if dropped && !validator.is_free(&q) {
            return Err(Unsettled::Penetrating);
        }
        if !space.contains(&q) {
            return Err(Unsettled::OutOfBounds);
        }
        let keep = self.margin + self.tolerance + KEEP_SLACK;
        if touched
            .iter()
            .all(|s| self.world.is_within_of(&q, s.obstacle, keep))
        {
            Ok(q)
        } else {
            Err(Unsettled::Floating)
        }
    }

    /// Conservative advancement along −n until the part is within the band
    /// of some obstacle; says whether the part moved. The distance, a
    /// search for the closest pair, is asked only of a part outside the
    /// band: in contact most samples are in it already.
    fn drop(&self, mut q: Config, n: &Unit<Vector3<Real>>) -> Result<(Config, bool), Unsettled> {
        let (middle, outer) = (
            self.margin + self.tolerance / 2.0,
            self.margin + self.tolerance,
        );
        for step in 0..=DROP_STEPS {
            if self.world.is_within(&q, outer) {
                return Ok((q, step > 0));
            }
            if step == DROP_STEPS {
                break;
            }
            let Some((_, d)) = self.world.distance(&q, DROP_REACH) else {
                return Err(Unsettled::Floating);
            };
            q = Config::from_parts(
                Translation3::from(q.translation.vector - n.into_inner() * (d - middle)),
                q.rotation,
            );
        }
        Err(Unsettled::Floating)
    }
}
