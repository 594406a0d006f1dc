//! The validity checker: the part against the static obstacles of a scene.
//!
//! A bounding-volume hierarchy over the obstacles' world boxes is the broad
//! phase, so a check costs according to the geometry near the part, not to the
//! number of obstacles; parry3d's exact tests are the narrow phase. Surface
//! tests alone miss a part wholly inside a mesh obstacle (or an obstacle wholly
//! inside the part), so closed meshes are also tested for containment.

use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query;

use parry3d::shape::{Cuboid, SharedShape, TriMesh, TriMeshFlags};

use crate::mesh::Mesh;
use crate::na::{Isometry3, Point3, Unit, Vector3};
use crate::{Config, Real};

/// A shape that keeps what the containment test needs.
#[derive(Clone)]
pub struct Solid {
    pub shape: SharedShape,
    /// A point on the surface (a vertex), in the shape's frame.
    pub witness: Point3<Real>,
    /// Whether `shape.contains_point` means "inside the solid": true for boxes
    /// and for meshes with consistent outward orientation.
    pub closed: bool,
    pub is_box: bool,
    /// The shape's distinct vertices in its frame (a box's eight corners, a
    /// mesh's vertices with repeats merged): where a part touches a plane.
    pub vertices: Vec<Point3<Real>>,
}

/// The eight corners of the box of half extents `h` about the origin.
fn corners(h: &Vector3<Real>) -> Vec<Point3<Real>> {
    (0..8)
        .map(|i| {
            let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            Point3::new(sign(1) * h.x, sign(2) * h.y, sign(4) * h.z)
        })
        .collect()
}

/// `points` without exact repeats (an STL lists each corner once per
/// triangle that meets there).
fn distinct(points: &[Point3<Real>]) -> Vec<Point3<Real>> {
    let mut v = points.to_vec();
    v.sort_by(|a, b| {
        a.coords
            .as_slice()
            .partial_cmp(b.coords.as_slice())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    v.dedup();
    v
}

impl Solid {
    pub fn cuboid(size: [Real; 3]) -> Solid {
        let h = Vector3::new(size[0], size[1], size[2]) / 2.0;
        Solid {
            shape: SharedShape::new(Cuboid::new(h)),
            witness: Point3::from(h),
            closed: true,
            is_box: true,
            vertices: corners(&h),
        }
    }

    /// A mesh solid. Meshes whose orientation parry3d can use get
    /// containment tests; open or inconsistent ones are surface-only.
    pub fn mesh(mesh: &Mesh) -> Solid {
        let oriented = TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES;
        let build =
            |flags| TriMesh::with_flags(mesh.vertices.clone(), mesh.triangles.clone(), flags);
        let (trimesh, closed) = match build(oriented) {
            Ok(t) if t.pseudo_normals().is_some() && is_closed(mesh) => (t, true),
            _ => (
                build(TriMeshFlags::empty()).expect("a validated mesh has triangles"),
                false,
            ),
        };
        Solid {
            shape: SharedShape::new(trimesh),
            witness: mesh.vertices[mesh.triangles[0][0] as usize],
            closed,
            is_box: false,
            vertices: distinct(&mesh.vertices),
        }
    }
}

/// A closed mesh has a positive signed volume (outward-facing triangles).
fn is_closed(mesh: &Mesh) -> bool {
    let v: Real = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].coords);
            a.dot(&b.cross(&c))
        })
        .sum();
    v > 0.0
}

/// A static obstacle, placed in the scene frame.
#[derive(Clone)]
pub struct Obstacle {
    pub name: String,
    pub solid: Solid,
    pub pose: Isometry3<Real>,
    pub aabb: Aabb,
}

/// What a contact query reports for one obstacle near the part.
#[derive(Clone, Copy, Debug)]
pub struct SceneContact {
    pub obstacle: usize,
    /// Closest (or deepest) point on the part, scene frame.
    pub point_on_part: Point3<Real>,
    /// Closest (or deepest) point on the obstacle, scene frame.
    pub point_on_obstacle: Point3<Real>,
    /// Unit normal of the obstacle's surface, pointing out of the obstacle
    /// (towards the part).
    pub normal: Unit<Vector3<Real>>,
    /// Separation distance; negative when penetrating.
    pub distance: Real,
}

/// The part and the obstacles, with the broad phase built once.
#[derive(Clone)]
pub struct CollisionWorld {
    pub part: Solid,
    pub obstacles: Vec<Obstacle>,
    bvh: Bvh,
}

impl CollisionWorld {
    pub fn new(part: Solid, obstacles: Vec<Obstacle>) -> Self {
        let boxes: Vec<Aabb> = obstacles.iter().map(|o| o.aabb).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &boxes);
        CollisionWorld {
            part,
            obstacles,
            bvh,
        }
    }

    /// The same world with every box obstacle grown by `margin` on each side
    /// (a larger box, corners included).
    ///
    /// Edge validation checks against boxes grown by δ/2: between two checks
    /// no point of the part moves more than δ, so no point that is outside
    /// the grown box at both checks can have entered the true box in between.
    /// Mesh obstacles are not grown (their bound is the δ-tunnelling one).
    pub fn inflated(&self, margin: Real) -> CollisionWorld {
        self.grown(margin, false)
    }

    /// The same world with every box obstacle replaced by the set of points
    /// within `margin` of it (a box with rounded edges and corners), so that
    /// intersecting it means being exactly at most `margin` from the box.
    /// Slower to test than [`Self::inflated`]; used for proximity, not for
    /// edge validation.
    pub fn within(&self, margin: Real) -> CollisionWorld {
        self.grown(margin, true)
    }

    fn grown(&self, margin: Real, rounded: bool) -> CollisionWorld {
        let obstacles = self
            .obstacles
            .iter()
            .map(|o| match o.solid.shape.as_cuboid() {
                Some(c) if margin > 0.0 => {
                    let h = c.half_extents;
                    let solid = if rounded {
                        Solid {
                            shape: SharedShape::round_cuboid(h.x, h.y, h.z, margin),
                            witness: Point3::from(h),
                            closed: true,
                            is_box: true,
                            vertices: corners(&h),
                        }
                    } else {
                        let g = h.add_scalar(margin);
                        Solid::cuboid([2.0 * g.x, 2.0 * g.y, 2.0 * g.z])
                    };
                    let aabb = solid.shape.compute_aabb(&o.pose);
                    Obstacle {
                        name: o.name.clone(),
                        solid,
                        pose: o.pose,
                        aabb,
                    }
                }
                _ => o.clone(),
            })
            .collect();
        CollisionWorld::new(self.part.clone(), obstacles)
    }

    /// The obstacles whose boxes overlap `aabb`.
    pub fn obstacles_near(&self, aabb: &Aabb) -> impl Iterator<Item = usize> + '_ {
        let aabb = *aabb;
        self.bvh
            .leaves(move |node| node.aabb().intersects(&aabb))
            .map(|i| i as usize)
    }

    /// The first obstacle (in broad-phase order) that the part at `q`
    /// intersects, or `None` when `q` is collision-free.
    pub fn first_collision(&self, q: &Config) -> Option<usize> {
        let aabb = self.part.shape.compute_aabb(q);
        self.obstacles_near(&aabb)
            .find(|&i| self.intersects(q, &aabb, &self.obstacles[i]))
    }

    pub fn is_free(&self, q: &Config) -> bool {
        self.first_collision(q).is_none()
    }

    fn intersects(&self, q: &Config, part_aabb: &Aabb, o: &Obstacle) -> bool {
        let surfaces = query::intersection_test(q, &*self.part.shape, &o.pose, &*o.solid.shape)
            // An unsupported pair is treated as a collision: never a false "free".
            .unwrap_or(true);
        if surfaces {
            return true;
        }
        // A box is solid for parry3d already; meshes are hollow surfaces.
        if o.solid.closed && !o.solid.is_box && o.aabb.contains(part_aabb) {
            let p = q * self.part.witness;
            if o.solid.shape.contains_point(&o.pose, &p) {
                return true;
            }
        }
        if self.part.closed && part_aabb.contains(&o.aabb) {
            let p = o.pose * o.solid.witness;
            if self.part.shape.contains_point(q, &p) {
                return true;
            }
        }
        false
    }

    /// Contacts between the part at `q` and every obstacle closer than
    /// `prediction` (metres), penetrating ones included. This is parry3d's
    /// exact query: accurate, but far too slow for the 1 kHz device path.
    pub fn contacts(&self, q: &Config, prediction: Real) -> Vec<SceneContact> {
        let aabb = self.part.shape.compute_aabb(q).loosened(prediction);
        self.obstacles_near(&aabb)
            .filter_map(|i| {
                let o = &self.obstacles[i];
                let c = query::contact(&o.pose, &*o.solid.shape, q, &*self.part.shape, prediction)
                    .ok()
                    .flatten()?;
                Some(SceneContact {
                    obstacle: i,
                    point_on_part: c.point2,
                    point_on_obstacle: c.point1,
                    normal: c.normal1,
                    distance: c.dist,
                })
            })
            .collect()
    }

    /// The smallest distance from the part at `q` to an obstacle, searching
    /// only up to `max_distance`; `None` when nothing is that close.
    pub fn distance(&self, q: &Config, max_distance: Real) -> Option<(usize, Real)> {
        let aabb = self.part.shape.compute_aabb(q).loosened(max_distance);
        self.obstacles_near(&aabb)
            .filter_map(|i| {
                let o = &self.obstacles[i];
                let d = query::distance(q, &*self.part.shape, &o.pose, &*o.solid.shape).ok()?;
                (d <= max_distance).then_some((i, d))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// A world of axis-aligned boxes (full sizes, centres) around a 0.1 m cube,
/// for the unit tests of the queries built on worlds.
#[cfg(test)]
pub(crate) fn boxes(specs: &[([Real; 3], [Real; 3])]) -> CollisionWorld {
    let obstacles = specs
        .iter()
        .enumerate()
        .map(|(i, (size, at))| {
            let solid = Solid::cuboid(*size);
            let pose = Isometry3::translation(at[0], at[1], at[2]);
            let aabb = solid.shape.compute_aabb(&pose);
            Obstacle {
                name: format!("box {i}"),
                solid,
                pose,
                aabb,
            }
        })
        .collect();
    CollisionWorld::new(Solid::cuboid([0.1, 0.1, 0.1]), obstacles)
}
