//! The touched set: every surface the part touches at once, as the
//! operator state carries it beside the paper's one contact plane.
//!
//! In a tube or a hole the part leans on two to four walls at once; a
//! contact sample that keeps only the first wall's plane pushes the part
//! into the others (95 % of the one-plane shooter's rejections in
//! narrow_tunnels' tube were "penetrating"). Each touched surface is one
//! obstacle closer than the contact threshold, with its contact point, its
//! normal (stable as the gap closes, on edges and ridges too:
//! [`CollisionWorld::surface_normal`]) and its gap. The multi-surface
//! shooter ([`super::multi_surface`]) moves the part only in the directions
//! those normals leave free, and keeps it within reach of every one.
//!
//! One surface per obstacle: a mesh obstacle that is a whole tube gives its
//! nearest wall only (each box of the shipped scenes is one wall).

use crate::geometry::collision::CollisionWorld;
use crate::na::{Point3, Unit, Vector3};
use crate::{Config, Real};

/// Most surfaces kept: a box in a square hole touches four walls, a corner
/// two more.
pub const MAX_TOUCHED: usize = 6;

/// One surface the part touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    pub obstacle: usize,
    /// The closest (or deepest) point of the obstacle (scene frame).
    pub point: Point3<Real>,
    /// Out of the surface, towards the part.
    pub normal: Unit<Vector3<Real>>,
    /// The gap (metres); 0 or negative when the part is in the obstacle.
    pub gap: Real,
}

/// The surfaces the part touches, nearest first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touched {
    surfaces: [Option<Surface>; MAX_TOUCHED],
}

impl Default for Touched {
    fn default() -> Self {
        Touched::EMPTY
    }
}

impl Touched {
    pub const EMPTY: Touched = Touched {
        surfaces: [None; MAX_TOUCHED],
    };

    /// Every obstacle closer than `threshold` to the part at `q`, nearest
    /// first (the nearest [`MAX_TOUCHED`] of them).
    pub fn of(world: &CollisionWorld, q: &Config, threshold: Real) -> Touched {
        let mut found: Vec<Surface> = world
            .contacts_with_normals(q, threshold)
            .into_iter()
            .filter(|(c, _)| c.distance <= threshold)
            .map(|(c, normal)| Surface {
                obstacle: c.obstacle,
                point: c.point_on_obstacle,
                normal,
                gap: c.distance,
            })
            .collect();
        found.sort_by(|a, b| a.gap.total_cmp(&b.gap).then(a.obstacle.cmp(&b.obstacle)));
        let mut t = Touched::EMPTY;
        for (slot, s) in t.surfaces.iter_mut().zip(found) {
            *slot = Some(s);
        }
        t
    }

    pub fn iter(&self) -> impl Iterator<Item = &Surface> {
        self.surfaces.iter().flatten()
    }

    pub fn len(&self) -> usize {
        self.iter().count()
    }

    pub fn is_empty(&self) -> bool {
        self.surfaces[0].is_none()
    }

    /// The in-plane directions (unit, orthogonal) that the touched surfaces
    /// other than the plane with normal `n` constrain: the part of each
    /// such normal that lies in the plane. A wall parallel to the plane
    /// (the opposite wall of a slot) constrains none of them.
    fn constrained_directions(&self, n: &Unit<Vector3<Real>>) -> Vec<Unit<Vector3<Real>>> {
        let mut basis: Vec<Unit<Vector3<Real>>> = Vec::new();
        for s in self.iter() {
            let mut m = s.normal.into_inner() - n.into_inner() * s.normal.dot(n);
            for b in &basis {
                m -= b.into_inner() * m.dot(b);
            }
            // Nearly parallel to the plane, or to a direction already kept.
            if m.norm() > PARALLEL {
                basis.push(Unit::new_normalize(m));
            }
        }
        basis
    }

    /// `d` (in the plane of normal `n`) without its components along the
    /// constrained directions: a motion that keeps every touched surface.
    pub fn free_part(&self, d: &Vector3<Real>, n: &Unit<Vector3<Real>>) -> Vector3<Real> {
        let mut d = d - n.into_inner() * d.dot(n);
        for m in self.constrained_directions(n) {
            d -= m.into_inner() * d.dot(&m);
        }
        d
    }
}

/// A surface whose normal leaves less than this in the plane (sin of the
/// angle, about 25°) is taken as parallel to it.
const PARALLEL: Real = 0.42;
