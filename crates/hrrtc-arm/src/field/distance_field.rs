//! A signed distance field of the static obstacles: the cheap scene query of
//! 6-DoF haptic rendering. This module owns the field's layout, its build
//! and its lookups; the exact distance it samples is in
//! [`crate::field::exact_distance`], the part's probe of it in
//! [`crate::field::shell_contacts`].
//!
//! In the spirit of McNeely, Puterbaugh and Troy's voxmap-pointshell
//! (SIGGRAPH 1999): the scene is sampled once into voxels, and the moving
//! part is probed by its
//! [`PointShell`](crate::field::point_shell::PointShell), one lookup per shell point. A
//! lookup costs a few tens of nanoseconds whatever the meshes, where parry3d's
//! exact mesh–mesh `contact` costs about 120 µs on average and milliseconds
//! in the worst case.
//!
//! Layout, for thin plates in metre-sized scenes: the region is cut into
//! bricks of [`BRICK`]³ cells. Exact signed distances are kept on every brick
//! corner (a coarse grid), and on every node of the bricks that come within
//! `band` of a surface (a narrow band, `(BRICK + 1)³` values per brick, so a
//! lookup never leaves its brick). Elsewhere a brick is marked "far outside"
//! or "far inside": there |distance| > band, and the coarse grid gives an
//! approximate value. Memory therefore grows with the obstacles' surface
//! area, not with the region's volume.
//!
//! Accuracy: values are trilinear interpolations of exact samples, so they
//! are exact (to f32) near flat faces and within about half a cell near
//! edges and corners (tested below). The sign is right wherever a plate is at
//! least two cells thick. Distances are negative inside an obstacle. Inside a
//! pile of boxes the depth is the distance to the pile's boundary: the parts
//! of the boxes' faces no other solid covers ([`crate::field::union_boundary`]), so
//! neither the seam between two abutting pieces of a wall nor a face covered
//! in part (a tube's block over its neighbours) misleads it. A mesh's own
//! surface counts whole: where two obstacles overlap, the depth may be
//! under-estimated near a mesh face inside the other. An open (not closed)
//! mesh is given a skin one cell thick on each side so that it has an inside.

use parry3d::bounding_volume::{Aabb, BoundingVolume};
use rayon::prelude::*;

use crate::field::exact_distance::Sampler;
use hrrtc_core::geometry::collision::CollisionWorld;
use hrrtc_core::na::{Point3, Vector3};
use hrrtc_core::space::ConfigSpace;
use hrrtc_core::Real;

/// Cells along a brick's edge.
pub const BRICK: usize = 8;
const NODES: usize = BRICK + 1;
const BRICK_VALUES: usize = NODES * NODES * NODES;
/// The cell size [`DistanceField::for_world`] uses.
pub use super::DEFAULT_CELL;
/// A build that would need more than this many bytes is refused.
pub const MAX_BYTES: usize = 400 << 20;

const FAR_OUT: u32 = u32::MAX;
const FAR_IN: u32 = u32::MAX - 1;

#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    #[error(
        "distance field: cell size and band must be positive and finite (cell {cell}, band {band})"
    )]
    BadSize { cell: Real, band: Real },
    #[error("distance field: the region is empty or not finite")]
    BadRegion,
    #[error(
        "distance field: {bytes} bytes needed, more than the {limit}-byte limit; use a larger cell"
    )]
    TooLarge { bytes: usize, limit: usize },
}

/// A narrow-band signed distance field of a world's obstacles.
#[derive(Clone, Debug)]
pub struct DistanceField {
    origin: Point3<Real>,
    cell: Real,
    inv_cell: Real,
    band: Real,
    /// Bricks along x, y, z.
    bricks: [usize; 3],
    /// Exact distances at brick corners, `(bricks + 1)` per axis, x fastest.
    coarse: Vec<Real>,
    /// Per brick: an index into `dense`, or FAR_OUT / FAR_IN.
    slots: Vec<u32>,
    dense: Vec<Real>,
}

/// The region a part can reach in `space`: the bounds grown by the part's
/// radius and `margin`.
pub fn reachable_region(space: &ConfigSpace, margin: Real) -> Aabb {
    Aabb::new(space.min, space.max).loosened(space.radius + margin)
}

impl DistanceField {
    /// The field of `world`'s obstacles over its part's reachable region at
    /// [`DEFAULT_CELL`], with a band of two cells.
    pub fn for_world(world: &CollisionWorld, space: &ConfigSpace) -> Result<Self, FieldError> {
        let band = 2.0 * DEFAULT_CELL;
        let region = reachable_region(space, band + BRICK as Real * DEFAULT_CELL);
        DistanceField::build(world, region, DEFAULT_CELL, band)
    }

    /// Samples the obstacles of `world` over `region` at `cell` (metres),
    /// keeping exact samples within `band` of the surfaces. Uses up to four
    /// threads.
    pub fn build(
        world: &CollisionWorld,
        region: Aabb,
        cell: Real,
        band: Real,
    ) -> Result<Self, FieldError> {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(4));
        // A pool of its own, so the build takes no more threads than that
        // whatever else runs; without one, the build runs on this thread.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("hrrtc-field-{i}"))
            .build()
            .ok();
        DistanceField::build_on(world, region, cell, band, pool.as_ref())
    }

    /// [`build`](Self::build) on `pool` (on this thread for `None`): the
    /// same field, bit for bit, whatever the threads.
    fn build_on(
        world: &CollisionWorld,
        region: Aabb,
        cell: Real,
        band: Real,
        pool: Option<&rayon::ThreadPool>,
    ) -> Result<Self, FieldError> {
        let grid = Grid::new(region, cell, band)?;
        let sampler = Sampler::new(world);
        let coarse = map_indices(pool, grid.n_coarse(), |i| sampler.distance(&grid.corner(i)));
        let kinds = map_indices(pool, grid.n_bricks(), |b| grid.classify(&sampler, b));
        let near: Vec<usize> = (0..grid.n_bricks()).filter(|&b| kinds[b] == 0).collect();
        let bytes = grid.fixed_bytes() + 4 * BRICK_VALUES * near.len();
        if bytes > MAX_BYTES {
            return Err(FieldError::TooLarge {
                bytes,
                limit: MAX_BYTES,
            });
        }
        let mut slots = kinds;
        for (k, &b) in near.iter().enumerate() {
            slots[b] = k as u32;
        }
        let dense = map_indices(pool, near.len() * BRICK_VALUES, |i| {
            let node = grid.dense_node(near[i / BRICK_VALUES], i % BRICK_VALUES);
            sampler.distance(&node)
        });
        Ok(DistanceField {
            origin: grid.origin,
            cell,
            inv_cell: 1.0 / cell,
            band,
            bricks: grid.bricks,
            coarse,
            slots,
            dense,
        })
    }

    pub fn cell(&self) -> Real {
        self.cell
    }

    pub fn band(&self) -> Real {
        self.band
    }

    /// The sampled region.
    pub fn region(&self) -> Aabb {
        let len = self.cell * BRICK as Real;
        let size = Vector3::new(
            self.bricks[0] as Real,
            self.bricks[1] as Real,
            self.bricks[2] as Real,
        ) * len;
        Aabb::new(self.origin, self.origin + size)
    }

    /// Bricks kept at full resolution.
    pub fn dense_bricks(&self) -> usize {
        self.dense.len() / BRICK_VALUES
    }

    /// Heap bytes held by the field.
    pub fn memory_bytes(&self) -> usize {
        4 * (self.coarse.len() + self.slots.len() + self.dense.len())
    }

    pub(super) fn brick_diagonal(&self) -> Real {
        self.cell * BRICK as Real * (3.0 as Real).sqrt()
    }

    /// The signed distance at `p` (metres, negative inside). Outside the
    /// region, the value at the nearest point of the region plus the distance
    /// to it.
    pub fn distance(&self, p: &Point3<Real>) -> Real {
        self.distance_and_gradient(p).0
    }

    /// The signed distance at `p` and its gradient (the direction out of the
    /// nearest obstacle, not normalised; about unit length near surfaces).
    pub fn distance_and_gradient(&self, p: &Point3<Real>) -> (Real, Vector3<Real>) {
        self.lookup(p, false)
            .unwrap_or((Real::INFINITY, Vector3::zeros()))
    }

    /// Like [`distance_and_gradient`](Self::distance_and_gradient) but
    /// `None` when `p` lies in a brick that is far outside every obstacle and
    /// `threshold` is within the band: the servo loop's cheap path.
    pub(super) fn near_distance_and_gradient(
        &self,
        p: &Point3<Real>,
        threshold: Real,
    ) -> Option<(Real, Vector3<Real>)> {
        self.lookup(p, threshold <= self.band)
    }

    fn lookup(&self, p: &Point3<Real>, skip_far_out: bool) -> Option<(Real, Vector3<Real>)> {
        let u = (p - self.origin) * self.inv_cell;
        let mut outside = Vector3::zeros();
        let mut uc = [0.0 as Real; 3];
        let mut bi = [0usize; 3];
        for k in 0..3 {
            let top = (self.bricks[k] * BRICK) as Real;
            let v = if u[k].is_nan() { 0.0 } else { u[k] };
            let c = v.clamp(0.0, top);
            outside[k] = (v - c) * self.cell;
            uc[k] = c;
            bi[k] = ((c as usize) / BRICK).min(self.bricks[k] - 1);
        }
        let b = bi[0] + self.bricks[0] * (bi[1] + self.bricks[1] * bi[2]);
        let slot = self.slots[b];
        if slot == FAR_OUT && skip_far_out {
            return None;
        }
        let local = [0, 1, 2].map(|k| uc[k] - (bi[k] * BRICK) as Real);
        let (d, g) = if slot == FAR_OUT || slot == FAR_IN {
            // Coarse: the brick is one cell of the corner grid.
            let f = local.map(|l| l / BRICK as Real);
            let (nx, ny) = (self.bricks[0] + 1, self.bricks[1] + 1);
            let at = |x: usize, y: usize, z: usize| {
                self.coarse[(bi[0] + x) + nx * ((bi[1] + y) + ny * (bi[2] + z))]
            };
            let (d, g) = trilinear(f, at);
            (d, g / (self.cell * BRICK as Real))
        } else {
            let base = slot as usize * BRICK_VALUES;
            let ci = local.map(|l| (l as usize).min(BRICK - 1));
            let f = [0, 1, 2].map(|k| local[k] - ci[k] as Real);
            let at = |x: usize, y: usize, z: usize| {
                self.dense[base + (ci[0] + x) + NODES * ((ci[1] + y) + NODES * (ci[2] + z))]
            };
            let (d, g) = trilinear(f, at);
            (d, g * self.inv_cell)
        };
        let out = outside.norm();
        if out > 0.0 {
            // Beyond the region: grow the distance and point away from it.
            return Some((d + out, outside / out));
        }
        Some((d, g))
    }
}

/// Trilinear interpolation in a unit cell and its gradient (per unit of `f`).
fn trilinear(f: [Real; 3], at: impl Fn(usize, usize, usize) -> Real) -> (Real, Vector3<Real>) {
    let [x, y, z] = f;
    let c = |i, j, k| at(i, j, k);
    let (c000, c100, c010, c110) = (c(0, 0, 0), c(1, 0, 0), c(0, 1, 0), c(1, 1, 0));
    let (c001, c101, c011, c111) = (c(0, 0, 1), c(1, 0, 1), c(0, 1, 1), c(1, 1, 1));
    let c00 = c000 + (c100 - c000) * x;
    let c10 = c010 + (c110 - c010) * x;
    let c01 = c001 + (c101 - c001) * x;
    let c11 = c011 + (c111 - c011) * x;
    let c0 = c00 + (c10 - c00) * y;
    let c1 = c01 + (c11 - c01) * y;
    let d = c0 + (c1 - c0) * z;
    let dz = c1 - c0;
    let dy = (c10 - c00) * (1.0 - z) + (c11 - c01) * z;
    let dx0 = (c100 - c000) * (1.0 - y) + (c110 - c010) * y;
    let dx1 = (c101 - c001) * (1.0 - y) + (c111 - c011) * y;
    let dx = dx0 * (1.0 - z) + dx1 * z;
    (d, Vector3::new(dx, dy, dz))
}

fn unflatten(i: usize, dims: [usize; 2]) -> (usize, usize, usize) {
    (
        i % dims[0],
        (i / dims[0]) % dims[1],
        i / (dims[0] * dims[1]),
    )
}

/// The bricks a build lays over its region, before any sample.
struct Grid {
    origin: Point3<Real>,
    cell: Real,
    band: Real,
    /// Bricks along x, y, z.
    bricks: [usize; 3],
}

impl Grid {
    fn new(region: Aabb, cell: Real, band: Real) -> Result<Grid, FieldError> {
        if !(cell.is_finite() && cell > 0.0 && band.is_finite() && band >= 0.0) {
            return Err(FieldError::BadSize { cell, band });
        }
        let size = region.maxs - region.mins;
        if !(size.iter().all(|s| s.is_finite() && *s > 0.0)) {
            return Err(FieldError::BadRegion);
        }
        let brick_len = cell * BRICK as Real;
        let grid = Grid {
            origin: region.mins,
            cell,
            band,
            bricks: [0, 1, 2].map(|k| ((size[k] / brick_len).ceil() as usize).max(1)),
        };
        let fixed = grid.fixed_bytes();
        if fixed > MAX_BYTES {
            return Err(FieldError::TooLarge {
                bytes: fixed,
                limit: MAX_BYTES,
            });
        }
        Ok(grid)
    }

    fn brick_len(&self) -> Real {
        self.cell * BRICK as Real
    }

    fn n_bricks(&self) -> usize {
        self.bricks.iter().product::<usize>()
    }

    fn n_coarse(&self) -> usize {
        self.bricks.iter().map(|b| b + 1).product::<usize>()
    }

    /// The bytes of the coarse grid and the brick slots.
    fn fixed_bytes(&self) -> usize {
        4 * (self.n_coarse() + self.n_bricks())
    }

    /// Brick corner `i` of the coarse grid, x fastest.
    fn corner(&self, i: usize) -> Point3<Real> {
        let (x, y, z) = unflatten(i, [self.bricks[0] + 1, self.bricks[1] + 1]);
        self.origin + Vector3::new(x as Real, y as Real, z as Real) * self.brick_len()
    }

    /// Brick `b`'s kind from the distance at its centre: FAR_OUT, FAR_IN,
    /// or 0 for a brick within the band (kept dense).
    fn classify(&self, sampler: &Sampler, b: usize) -> u32 {
        let brick_len = self.brick_len();
        let half_diagonal = brick_len * (3.0 as Real).sqrt() / 2.0;
        let (x, y, z) = unflatten(b, [self.bricks[0], self.bricks[1]]);
        let c = self.origin
            + Vector3::new(x as Real + 0.5, y as Real + 0.5, z as Real + 0.5) * brick_len;
        let d = sampler.distance(&c);
        // 1-Lipschitz: every point of the brick is within half a diagonal.
        if d - half_diagonal > self.band {
            FAR_OUT
        } else if -d - half_diagonal > self.band {
            FAR_IN
        } else {
            0
        }
    }

    /// Node `k` (of the brick's `NODES`³, x fastest) of brick `b`.
    fn dense_node(&self, b: usize, k: usize) -> Point3<Real> {
        let (bx, by, bz) = unflatten(b, [self.bricks[0], self.bricks[1]]);
        let (x, y, z) = unflatten(k, [NODES, NODES]);
        let node = Vector3::new(
            (bx * BRICK + x) as Real,
            (by * BRICK + y) as Real,
            (bz * BRICK + z) as Real,
        );
        self.origin + node * self.cell
    }
}

/// `f(0..n)` in order, on `pool`'s threads (on this one for `None`). Each
/// value depends on its index alone, so the result is the same whatever the
/// threads and however rayon splits the work.
fn map_indices<T: Send>(
    pool: Option<&rayon::ThreadPool>,
    n: usize,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Vec<T> {
    match pool {
        Some(pool) => pool.install(|| (0..n).into_par_iter().map(f).collect()),
        None => (0..n).map(f).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::exact_distance::exact_distance;
    use hrrtc_core::geometry::collision::{boxes, Obstacle, Solid};
    use hrrtc_core::geometry::mesh::Mesh;
    use hrrtc_core::na::Isometry3;
    use hrrtc_core::rng::Rng;

    fn region(h: Real) -> Aabb {
        Aabb::new(Point3::new(-h, -h, -h), Point3::new(h, h, h))
    }

    #[test]
    fn plate_distances_signs_and_gradients() {
        // A 1 cm plate across x = 0.
        let w = boxes(&[([0.01, 0.3, 0.3], [0.0, 0.0, 0.0])]);
        let f = DistanceField::build(&w, region(0.2), 0.0025, 0.005).unwrap();
        for (x, want) in [
            (0.02, 0.015),
            (0.006, 0.001),
            (0.003, -0.002),
            (-0.004, -0.001),
            (-0.03, 0.025),
        ] {
            let (d, g) = f.distance_and_gradient(&Point3::new(x, 0.013, -0.021));
            assert!((d - want).abs() < 2e-4, "x {x}: {d} vs {want}");
            if d.abs() < 0.005 {
                let sign = if x > 0.0 { 1.0 } else { -1.0 };
                assert!(
                    (g.normalize().x - sign).abs() < 1e-3,
                    "x {x}: gradient {g:?}"
                );
            }
        }
        assert!(
            f.dense_bricks() > 0 && f.dense_bricks() < 1000,
            "{}",
            f.dense_bricks()
        );
    }

    #[test]
    fn near_surface_values_match_the_exact_distance() {
        let w = boxes(&[
            ([0.1, 0.05, 0.2], [0.02, 0.0, 0.0]),
            ([0.04, 0.04, 0.04], [-0.08, 0.05, 0.03]),
        ]);
        let cell = 0.004;
        let f = DistanceField::build(&w, region(0.2), cell, 2.0 * cell).unwrap();
        let mut rng = Rng::new(3);
        let mut checked = 0;
        for _ in 0..6_000 {
            let p = Point3::new(
                rng.range(-0.15, 0.15),
                rng.range(-0.15, 0.15),
                rng.range(-0.15, 0.15),
            );
            let exact = exact_distance(&w, &p);
            if exact.abs() < 2.0 * cell {
                checked += 1;
                let d = f.distance(&p);
                assert!((d - exact).abs() < 0.5 * cell, "{p:?}: {d} vs {exact}");
                if exact.abs() > 0.5 * cell {
                    assert_eq!(d < 0.0, exact < 0.0, "{p:?}");
                }
            }
        }
        assert!(checked > 60, "{checked}");
    }

    #[test]
    fn abutting_boxes_have_no_seam_inside() {
        // Two boxes sharing the face y = 0 make one 4 cm thick slab: just
        // under its top, the depth is measured to the top, not to the seam.
        let w = boxes(&[
            ([0.04, 0.1, 0.1], [0.0, -0.05, 0.0]),
            ([0.04, 0.1, 0.1], [0.0, 0.05, 0.0]),
        ]);
        let d = exact_distance(&w, &Point3::new(0.019, -0.0005, 0.0));
        assert!((d + 0.001).abs() < 1e-5, "{d}");
        let f = DistanceField::build(&w, region(0.15), 0.0025, 0.005).unwrap();
        let (d, g) = f.distance_and_gradient(&Point3::new(0.019, -0.0004, 0.0));
        assert!((d + 0.001).abs() < 2e-4, "{d}");
        assert!(g.normalize().x > 0.99, "{g:?}");
    }

    #[test]
    fn bad_sizes_are_refused() {
        let w = boxes(&[([0.1, 0.1, 0.1], [0.0, 0.0, 0.0])]);
        assert!(matches!(
            DistanceField::build(&w, region(0.2), 0.0, 0.01),
            Err(FieldError::BadSize { .. })
        ));
        assert!(matches!(
            DistanceField::build(&w, region(0.2), Real::NAN, 0.01),
            Err(FieldError::BadSize { .. })
        ));
        assert!(matches!(
            DistanceField::build(&w, region(50.0), 1e-4, 0.0),
            Err(FieldError::TooLarge { .. })
        ));
        let empty = Aabb::new(Point3::origin(), Point3::origin());
        assert!(matches!(
            DistanceField::build(&w, empty, 0.01, 0.01),
            Err(FieldError::BadRegion)
        ));
    }

    #[test]
    fn queries_outside_the_region_and_nan_do_not_panic() {
        let w = boxes(&[([0.1, 0.1, 0.1], [0.0, 0.0, 0.0])]);
        let f = DistanceField::build(&w, region(0.2), 0.01, 0.02).unwrap();
        assert!(f.distance(&Point3::new(5.0, 0.0, 0.0)) > 4.0);
        let _ = f.distance(&Point3::new(Real::NAN, 0.0, Real::INFINITY));
    }

    #[test]
    fn the_parallel_build_is_the_one_thread_build_bit_for_bit() {
        // A plate with a block through it (the union boundary's depths) and
        // a mesh beside them, sampled on three threads and on one.
        let w = CollisionWorld::new(
            Solid::cuboid([0.1, 0.1, 0.1]),
            vec![
                Obstacle::new(
                    "plate",
                    Solid::cuboid([0.01, 0.3, 0.3]),
                    Isometry3::identity(),
                ),
                Obstacle::new(
                    "block",
                    Solid::cuboid([0.04, 0.04, 0.04]),
                    Isometry3::translation(0.0, 0.05, 0.03),
                ),
                Obstacle::new(
                    "mesh",
                    Solid::mesh(&mut Mesh::cuboid([0.05, 0.05, 0.05])),
                    Isometry3::translation(0.06, -0.05, 0.0),
                ),
            ],
        );
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let build = |pool| DistanceField::build_on(&w, region(0.2), 0.004, 0.008, pool).unwrap();
        let (parallel, alone) = (build(Some(&pool)), build(None));
        let bits = |v: &[Real]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert!(parallel.dense_bricks() > 0);
        assert_eq!(parallel.slots, alone.slots);
        assert_eq!(bits(&parallel.coarse), bits(&alone.coarse));
        assert_eq!(bits(&parallel.dense), bits(&alone.dense));
    }
}
