//! The exact signed distance to the union of the obstacles, which the field
//! samples: outside, the nearest obstacle's distance; inside, the distance
//! to the union's boundary (uncovered box faces, or the surface of a mesh
//! holding the point), so that neither seams between abutting boxes nor
//! faces covered in part mislead the depth.

use crate::field::union_boundary::UnionBoundary;
use hrrtc_core::geometry::collision::CollisionWorld;
use hrrtc_core::na::Point3;
use hrrtc_core::Real;

use super::DEFAULT_CELL;

/// Half-thickness given to open meshes (metres): one cell of
/// [`DEFAULT_CELL`].
const SKIN: Real = DEFAULT_CELL;

/// Exact signed distances to the union of the obstacles.
pub(super) struct Sampler<'a> {
    world: &'a CollisionWorld,
    boundary: UnionBoundary,
}

impl<'a> Sampler<'a> {
    pub(super) fn new(world: &'a CollisionWorld) -> Self {
        Sampler {
            world,
            boundary: UnionBoundary::new(world),
        }
    }

    pub(super) fn distance(&self, p: &Point3<Real>) -> Real {
        let obstacles = &self.world.obstacles;
        if obstacles.is_empty() {
            return Real::MAX / 4.0;
        }
        // Outside every obstacle the union's distance is the smallest one.
        // Inside, it is the distance to the union's boundary: the uncovered
        // parts of the boxes' faces, or the surface of a mesh holding p.
        let mut outside = Real::INFINITY;
        let mut inside = false;
        let mut in_box = None;
        let mut depth = Real::INFINITY;
        let mut mesh_surface = Real::INFINITY;
        for o in obstacles {
            if let Some(c) = o.solid.shape.as_cuboid() {
                let l = o.pose.inverse_transform_point(p);
                let q = l.coords.abs() - c.half_extents;
                if q.max() > 0.0 {
                    outside = outside.min(q.map(|v| v.max(0.0)).norm());
                } else {
                    inside = true;
                    // The box's own depth: the deepest fallback, for a point
                    // whose every box face is covered.
                    in_box = Some(in_box.map_or(-q.max(), |d: Real| d.max(-q.max())));
                }
                continue;
            }
            let proj = o.solid.shape.project_point(&o.pose, p, false);
            let d = (proj.point - p).norm();
            if o.solid.closed {
                if o.solid.contains_point(&o.pose, p) {
                    inside = true;
                    depth = depth.min(d);
                } else {
                    outside = outside.min(d);
                    // A mesh covers box faces point by point only, so the
                    // edge of its footprint on a face is found nowhere else:
                    // its surface bounds the depth (from below the truth,
                    // where that surface lies inside a box).
                    mesh_surface = mesh_surface.min(d);
                }
            } else if d < SKIN {
                inside = true;
                depth = depth.min(SKIN - d);
            } else {
                outside = outside.min(d - SKIN);
            }
        }
        if !inside {
            return outside;
        }
        if let Some(fallback) = in_box {
            depth = self
                .boundary
                .distance(self.world, p, depth.min(mesh_surface));
            if !depth.is_finite() {
                depth = fallback;
            }
        }
        -depth
    }
}

/// The exact signed distance used to build a field, for tests and tools
/// that want to check a field against it.
pub fn exact_distance(world: &CollisionWorld, p: &Point3<Real>) -> Real {
    Sampler::new(world).distance(p)
}
