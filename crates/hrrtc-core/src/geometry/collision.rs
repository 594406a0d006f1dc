//! The validity checker: the part against the static obstacles of a scene.
//!
//! A bounding-volume hierarchy over the obstacles' world boxes is the broad
//! phase, so a check costs according to the geometry near the part, not to the
//! number of obstacles. The narrow phase is parry3d's exact tests where a box
//! is involved, and a traversal of both triangle trees ([`crate::geometry::mesh_pair`])
//! between meshes. Surface tests alone miss a part wholly inside a solid
//! (or a solid wholly inside the part), so solids are also tested for
//! containment; which meshes are solids is [`crate::geometry::solidity`]'s decision.
//!
//! An obstacle may carry a margin: it then stands for every point within
//! that distance of it, exactly (the distance between the triangles), which
//! is how mesh obstacles are grown for edge validation and for the contact
//! band. Box obstacles are grown into larger boxes instead, which is faster
//! and only more cautious.

use std::sync::Arc;

use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query;

use parry3d::shape::{Cuboid, SharedShape, TriMesh, TriMeshFlags};

use crate::geometry::mesh::Mesh;
use crate::geometry::mesh_pair;
use crate::geometry::obb_tree::ObbTree;
use crate::geometry::solidity::{self, Solidity};
use crate::geometry::triangle_distance as td;
use crate::na::{Isometry3, Point3, Unit, Vector3};
use crate::{Config, Real};

/// One connected piece of a solid, for the containment test: parry3d's
/// shape of it alone (a mesh piece with its pseudo-normals), a point on its
/// surface, and its box, in the solid's frame.
#[derive(Clone)]
pub struct Body {
    pub shape: SharedShape,
    pub witness: Point3<Real>,
    pub aabb: Aabb,
}

/// A shape that keeps what the containment test needs.
#[derive(Clone)]
pub struct Solid {
    /// parry3d's shape: a cuboid for boxes, the triangle mesh for meshes.
    pub shape: SharedShape,
    /// The shape's triangles (a box's twelve) in a tree, for the mesh–mesh
    /// queries.
    pub tree: Arc<ObbTree>,
    /// Whether the shape has an inside: true for boxes and for the meshes
    /// [`solidity::classify`] calls solid.
    pub closed: bool,
    pub is_box: bool,
    /// The connected pieces of a closed shape (none for a surface). CAD
    /// exports overlap shells freely, and "inside" is decided piece by
    /// piece: inside the nearest face of the whole mesh may be outside it.
    pub bodies: Vec<Body>,
    /// What the solidity test decided (a box is [`Solidity::Solid`]).
    pub solidity: Solidity,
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

impl Solid {
    pub fn cuboid(size: [Real; 3]) -> Solid {
        let h = Vector3::new(size[0], size[1], size[2]) / 2.0;
        let m = Mesh::cuboid(size);
        let shape = SharedShape::new(Cuboid::new(h));
        Solid {
            bodies: vec![Body {
                shape: shape.clone(),
                witness: Point3::from(h),
                aabb: Aabb::new(Point3::from(-h), Point3::from(h)),
            }],
            shape,
            tree: Arc::new(ObbTree::new(&m.vertices, &m.triangles)),
            closed: true,
            is_box: true,
            solidity: Solidity::Solid,
            vertices: corners(&h),
        }
    }

    /// A mesh solid or surface: `mesh` is classified (pieces wound inwards
    /// are turned outwards in place, see [`solidity`]), and the pieces of a
    /// solid get containment tests.
    pub fn mesh(mesh: &mut Mesh) -> Solid {
        mesh.weld();
        let mut solidity = solidity::classify(mesh);
        let mut bodies = Vec::new();
        if solidity.is_solid() {
            for piece in solidity::components(mesh) {
                // The piece's own vertices only: an assembly of thousands of
                // pieces must not copy every vertex once per piece.
                let mut index = std::collections::HashMap::new();
                let mut vertices = Vec::new();
                let triangles: Vec<[u32; 3]> = piece
                    .iter()
                    .map(|&t| {
                        mesh.triangles[t].map(|v| {
                            *index.entry(v).or_insert_with(|| {
                                vertices.push(mesh.vertices[v as usize]);
                                vertices.len() as u32 - 1
                            })
                        })
                    })
                    .collect();
                let witness = vertices[0];
                let body = TriMesh::with_flags(vertices, triangles, TriMeshFlags::ORIENTED)
                    .ok()
                    .filter(|t| t.pseudo_normals().is_some());
                match body {
                    Some(t) => bodies.push(Body {
                        aabb: t.local_aabb(),
                        witness,
                        shape: SharedShape::new(t),
                    }),
                    None => {
                        // parry3d could not orient it after all: surface only.
                        solidity = Solidity::Inconsistent { bad_edges: 0 };
                        bodies.clear();
                        break;
                    }
                }
            }
        }
        let trimesh = TriMesh::with_flags(
            mesh.vertices.clone(),
            mesh.triangles.clone(),
            TriMeshFlags::empty(),
        )
        .expect("a validated mesh has triangles");
        Solid {
            shape: SharedShape::new(trimesh),
            tree: Arc::new(ObbTree::new(&mesh.vertices, &mesh.triangles)),
            closed: !bodies.is_empty(),
            is_box: false,
            bodies,
            solidity,
            vertices: mesh.vertices.clone(),
        }
    }

    /// Whether `p` (scene frame) is inside the solid placed at `pose`:
    /// inside one of its pieces. Always false for a surface.
    pub fn contains_point(&self, pose: &Isometry3<Real>, p: &Point3<Real>) -> bool {
        let local = pose.inverse_transform_point(p);
        self.bodies
            .iter()
            .any(|b| b.aabb.contains_local_point(&local) && b.shape.contains_local_point(&local))
    }
}

/// A static obstacle, placed in the scene frame.
#[derive(Clone)]
pub struct Obstacle {
    pub name: String,
    pub solid: Solid,
    pub pose: Isometry3<Real>,
    /// The obstacle stands for every point within this distance of its
    /// solid (metres; 0 for the solid itself).
    pub margin: Real,
    /// The world box of the solid grown by `margin`.
    pub aabb: Aabb,
}

impl Obstacle {
    /// `solid` at `pose`, without margin.
    pub fn new(name: impl Into<String>, solid: Solid, pose: Isometry3<Real>) -> Obstacle {
        let aabb = solid.shape.compute_aabb(&pose);
        Obstacle {
            name: name.into(),
            solid,
            pose,
            margin: 0.0,
            aabb,
        }
    }

    fn with_margin(&self, margin: Real) -> Obstacle {
        Obstacle {
            margin,
            aabb: self.solid.shape.compute_aabb(&self.pose).loosened(margin),
            ..self.clone()
        }
    }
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
    /// (towards the part): the normal of the touched face, or where the
    /// closest point is on an edge or a corner farther than
    /// [`FEATURE_GAP`], the direction to the part.
    pub normal: Unit<Vector3<Real>>,
    /// Separation distance; negative when penetrating a box, 0 when the
    /// part's surface crosses a mesh's or one holds the other.
    pub distance: Real,
}

/// Below this gap (metres) the direction between two closest points is
/// rounding noise, and a contact on an edge or a corner takes the normal of
/// the face that faces the part instead.
pub const FEATURE_GAP: Real = 1.0e-4;

/// Faces within this distance (metres) of a contact point meet there
/// ([`CollisionWorld::surface_normal`]).
pub const SURFACE_POINT: Real = 1.0e-5;

/// Closest pairs within this much (metres) of the smallest distance are
/// ties, decided for the face that faces the part best (a part lying on a
/// face next to its edge is as close to the side face's edge).
const TIE: f64 = 1.0e-6;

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

    /// The same world with every obstacle grown by `margin`: a box into a
    /// larger box (corners included), a mesh into the points within
    /// `margin` of it.
    ///
    /// Edge validation checks against obstacles grown by δ/2: between two
    /// checks no point of the part moves more than δ, so a point that is
    /// farther than δ/2 from an obstacle at both checks cannot have entered
    /// it in between (see `validation`).
    pub fn inflated(&self, margin: Real) -> CollisionWorld {
        self.grown(margin, false)
    }

    /// The same world with every obstacle replaced by the set of points
    /// within `margin` of it (a box with rounded edges and corners), so
    /// that intersecting it means being at most `margin` from the obstacle,
    /// exactly. Slower to test than [`Self::inflated`]; used for proximity,
    /// not for edge validation. Grown worlds answer collision queries only:
    /// their contacts and distances are the original obstacles'.
    pub fn within(&self, margin: Real) -> CollisionWorld {
        self.grown(margin, true)
    }

    fn grown(&self, margin: Real, rounded: bool) -> CollisionWorld {
        // A grown box is a new box and a rounded one forgets its rounding:
        // grow the scene's own obstacles only.
        debug_assert!(
            self.obstacles
                .iter()
                .all(|o| o.margin == 0.0 && o.solid.shape.as_round_cuboid().is_none()),
            "a grown world is not grown again"
        );
        let obstacles = self
            .obstacles
            .iter()
            .map(|o| match o.solid.shape.as_cuboid() {
                _ if margin <= 0.0 => o.clone(),
                Some(c) if !rounded => {
                    let g = c.half_extents.add_scalar(margin);
                    Obstacle::new(
                        o.name.clone(),
                        Solid::cuboid([2.0 * g.x, 2.0 * g.y, 2.0 * g.z]),
                        o.pose,
                    )
                }
                Some(c) => {
                    // parry3d's rounded box is exactly the points within
                    // `margin` of the box, and tests faster than triangles.
                    let h = c.half_extents;
                    let solid = Solid {
                        shape: SharedShape::round_cuboid(h.x, h.y, h.z, margin),
                        ..o.solid.clone()
                    };
                    Obstacle::new(o.name.clone(), solid, o.pose)
                }
                None => o.with_margin(margin),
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

    /// Whether the part at `q` intersects obstacle `index`.
    pub fn collides_with(&self, q: &Config, index: usize) -> bool {
        let aabb = self.part.shape.compute_aabb(q);
        let o = &self.obstacles[index];
        o.aabb.intersects(&aabb) && self.intersects(q, &aabb, o)
    }

    fn intersects(&self, q: &Config, part_aabb: &Aabb, o: &Obstacle) -> bool {
        let part = &self.part;
        let surfaces = if o.margin <= 0.0 && (part.is_box || o.solid.is_box) {
            query::intersection_test(q, &*part.shape, &o.pose, &*o.solid.shape)
                // An unsupported pair is treated as a collision: never a false "free".
                .unwrap_or(true)
        } else {
            // parry3d 0.25's cuboid–cuboid `distance` is wrong (0.160 m for
            // two boxes 1 mm apart), so boxes go through their triangles too.
            let relative = o.pose.inv_mul(q);
            mesh_pair::within(&part.tree, &relative, &o.solid.tree, o.margin)
        };
        surfaces || self.contained(q, part_aabb, o)
    }

    /// Whether a piece of the part is wholly inside a piece of `o`, or a
    /// piece of `o` wholly inside one of the part's, their surfaces apart.
    /// (A box is solid for parry3d's tests already, so only a mesh obstacle
    /// can hold the part; either can be held by a solid part.)
    fn contained(&self, q: &Config, part_aabb: &Aabb, o: &Obstacle) -> bool {
        let part = &self.part;
        if !(part.closed || o.solid.closed) {
            return false;
        }
        let world = |b: &Body, pose: &Isometry3<Real>, whole: &Aabb, single: bool| {
            if single {
                *whole
            } else {
                b.aabb.transform_by(pose)
            }
        };
        let (one_part, one_obstacle) = (part.bodies.len() == 1, o.solid.bodies.len() == 1);
        let solid_aabb = o.solid.shape.compute_aabb(&o.pose);
        for pb in &part.bodies {
            let pa = world(pb, q, part_aabb, one_part);
            for ob in &o.solid.bodies {
                let oa = world(ob, &o.pose, &solid_aabb, one_obstacle);
                if !o.solid.is_box
                    && oa.contains(&pa)
                    && ob.shape.contains_point(&o.pose, &(q * pb.witness))
                {
                    return true;
                }
                if pa.contains(&oa) && pb.shape.contains_point(q, &(o.pose * ob.witness)) {
                    return true;
                }
            }
        }
        false
    }

    /// Contacts between the part at `q` and every obstacle closer than
    /// `prediction` (metres), penetrating ones included. Exact, and far too
    /// slow for the 1 kHz device path.
    pub fn contacts(&self, q: &Config, prediction: Real) -> Vec<SceneContact> {
        let aabb = self.part.shape.compute_aabb(q).loosened(prediction);
        self.obstacles_near(&aabb)
            .filter_map(|i| self.contact(q, i, prediction))
            .collect()
    }

    /// [`Self::contacts`], each with its [`Self::surface_normal`]: the
    /// same answers from one search of the triangle pairs near the closest
    /// per obstacle, not two. The touched set asks this at every device
    /// reading in contact; on a part lying flat on a CAD face the pairs are
    /// thousands, and the second search was a third of the reading's cost.
    pub fn contacts_with_normals(
        &self,
        q: &Config,
        prediction: Real,
    ) -> Vec<(SceneContact, Unit<Vector3<Real>>)> {
        let aabb = self.part.shape.compute_aabb(q).loosened(prediction);
        self.obstacles_near(&aabb)
            .filter_map(|i| {
                let (c, near) = self.contact_and_pairs(q, i, prediction, SURFACE_POINT)?;
                Some((c, self.normal_from_pairs(q, &c, &near)))
            })
            .collect()
    }

    fn contact(&self, q: &Config, i: usize, prediction: Real) -> Option<SceneContact> {
        self.contact_and_pairs(q, i, prediction, 0.0)
            .map(|(c, _)| c)
    }

    /// The contact with obstacle `i`, and every pair of triangles within
    /// `extra` beyond the closest pair's ties (for the surface normal).
    fn contact_and_pairs(
        &self,
        q: &Config,
        i: usize,
        prediction: Real,
        extra: Real,
    ) -> Option<(SceneContact, Vec<mesh_pair::ClosestPair>)> {
        let o = &self.obstacles[i];
        let parry_contact = || {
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
        };
        let relative = o.pose.inv_mul(q);
        let centre = to_v(&(relative * self.part.shape.compute_local_aabb().center()));
        // Held inside the other (surfaces apart) is penetration too.
        let aabb = self.part.shape.compute_aabb(q);
        let contained = self.contained(q, &aabb, o);
        let reach = if contained { Real::MAX } else { prediction };
        let (pair, near) = self.closest_pair(&relative, o, reach, &centre, extra)?;
        let penetrating = pair.distance == 0.0 || contained;
        if penetrating && o.solid.is_box {
            // Penetrating a convex box: parry3d gives the depth and normal.
            return parry_contact().map(|c| (c, near));
        }
        let normal = feature_normal(o, &pair, &centre);
        let contact = SceneContact {
            obstacle: i,
            point_on_part: o.pose * to_point(&pair.on_a),
            point_on_obstacle: o.pose * to_point(&pair.on_b),
            normal: Unit::new_normalize(o.pose.rotation * normal),
            distance: if penetrating {
                0.0
            } else {
                pair.distance as Real
            },
        };
        Some((contact, near))
    }

    /// The normal of the surface at contact `c`, stable as the gap closes.
    /// Where the part lies on faces of the obstacle (some closest pair is
    /// inside a face), the mean of those faces' outward normals; where it
    /// touches only an edge or a corner (a part's corner above a ridge),
    /// the mean of every face that meets there: the bisector of a ridge.
    /// `contacts` switches on an edge from the direction to the part to one
    /// face's normal below [`FEATURE_GAP`], which turns a sampling plane by
    /// 45° over a 90° ridge at micrometre gaps; this does not depend on the
    /// gap. A box that the part penetrates keeps the depth's normal.
    pub fn surface_normal(&self, q: &Config, c: &SceneContact) -> Unit<Vector3<Real>> {
        if c.distance < 0.0 {
            return c.normal;
        }
        let o = &self.obstacles[c.obstacle];
        let reach = c.distance.max(0.0) + SURFACE_POINT;
        let relative = o.pose.inv_mul(q);
        let near = mesh_pair::within_pairs(&self.part.tree, &relative, &o.solid.tree, reach);
        self.normal_from_pairs(q, c, &near)
    }

    /// [`Self::surface_normal`] from `near`, the pairs of triangles within
    /// at least its reach (in the order of their search).
    fn normal_from_pairs(
        &self,
        q: &Config,
        c: &SceneContact,
        near: &[mesh_pair::ClosestPair],
    ) -> Unit<Vector3<Real>> {
        if c.distance < 0.0 {
            return c.normal;
        }
        let o = &self.obstacles[c.obstacle];
        let local = o.pose.inverse_transform_point(&c.point_on_obstacle);
        let towards = o.pose.inverse_transform_point(&c.point_on_part) - local;
        let part = o
            .pose
            .inverse_transform_point(&Point3::from(q.translation.vector))
            - local;
        // Faces of an open surface are turned towards the part.
        let side = to_v(&Point3::from(if towards.norm() > FEATURE_GAP {
            towards
        } else {
            part
        }));
        let outward = |t: &td::Tri| {
            td::normal(t).map(|n| {
                if o.solid.closed || n.dot(&side) >= 0.0 {
                    n
                } else {
                    -n
                }
            })
        };
        let mut faces: Vec<td::V> = Vec::new();
        // A face split into several triangles counts once.
        let add = |faces: &mut Vec<td::V>, n: Option<td::V>| {
            if let Some(n) = n.filter(|n| !faces.iter().any(|f| f.dot(n) > 1.0 - 1.0e-6)) {
                faces.push(n);
            }
        };
        let reach = (c.distance.max(0.0) + SURFACE_POINT) as f64;
        for pair in near.iter().filter(|p| p.distance <= reach) {
            let t = triangle(&o.solid.tree, pair.triangles.1);
            if barycentric(&t, &pair.on_b).iter().all(|&w| w > 1.0e-6) {
                add(&mut faces, outward(&t));
            }
        }
        if faces.is_empty() {
            let p = to_v(&local);
            for i in o.solid.tree.near_point(&local, SURFACE_POINT) {
                let t = triangle(&o.solid.tree, i);
                if (td::closest_on_triangle(&p, &t) - p).norm() <= SURFACE_POINT as f64 {
                    add(&mut faces, outward(&t));
                }
            }
        }
        let sum: td::V = faces.iter().sum();
        if sum.norm() < 1.0e-9 {
            return c.normal;
        }
        let n = sum / sum.norm();
        Unit::new_normalize(o.pose.rotation * Vector3::new(n.x as Real, n.y as Real, n.z as Real))
    }

    /// The closest pair of the part's and `o`'s triangles, ties decided for
    /// the obstacle face that faces `centre` (the part's middle, in `o`'s
    /// frame) best; and every pair within the ties' reach plus `extra`, in
    /// the order of their search.
    fn closest_pair(
        &self,
        relative: &Isometry3<Real>,
        o: &Obstacle,
        max_distance: Real,
        centre: &td::V,
        extra: Real,
    ) -> Option<(mesh_pair::ClosestPair, Vec<mesh_pair::ClosestPair>)> {
        let best = mesh_pair::closest(&self.part.tree, relative, &o.solid.tree, max_distance)?;
        let facing = |p: &mesh_pair::ClosestPair| {
            let t = triangle(&o.solid.tree, p.triangles.1);
            let to_part = centre - p.on_b;
            td::normal(&t).map_or(0.0, |n| n.dot(&to_part).abs() / to_part.norm().max(1e-12))
        };
        let tie_reach = (best.distance + TIE) as Real;
        // One search for the ties and the pairs beyond them: a pair within
        // the smaller reach is found by the larger search too, in the same
        // order.
        let near =
            mesh_pair::within_pairs(&self.part.tree, relative, &o.solid.tree, tie_reach + extra);
        let chosen = near
            .iter()
            .filter(|p| p.distance <= tie_reach as f64 && p.distance <= best.distance + TIE)
            .max_by(|a, b| facing(a).total_cmp(&facing(b)))
            .copied()
            .unwrap_or(best);
        Some((chosen, near))
    }

    /// Whether some obstacle comes within `margin` of the part at `q`
    /// (touching or holding counts): `distance(q, margin).is_some()`
    /// without the closest pair, stopping at the first pair of triangles
    /// that close. On a part lying flat on a CAD face every pair of
    /// overlapping triangles ties for the closest, and the exact distance
    /// must visit them all.
    pub fn is_within(&self, q: &Config, margin: Real) -> bool {
        let aabb = self.part.shape.compute_aabb(q);
        self.obstacles_near(&aabb.loosened(margin))
            .any(|i| self.obstacle_within(q, &aabb, i, margin))
    }

    /// Whether obstacle `i` comes within `margin` of the part at `q`:
    /// `distance_to(q, i, margin).is_some()`, as [`Self::is_within`] does it.
    pub fn is_within_of(&self, q: &Config, i: usize, margin: Real) -> bool {
        self.obstacle_within(q, &self.part.shape.compute_aabb(q), i, margin)
    }

    fn obstacle_within(&self, q: &Config, part_aabb: &Aabb, i: usize, margin: Real) -> bool {
        let o = &self.obstacles[i];
        let relative = o.pose.inv_mul(q);
        mesh_pair::within(&self.part.tree, &relative, &o.solid.tree, margin)
            || self.contained(q, part_aabb, o)
    }

    /// The smallest distance from the part at `q` to an obstacle, searching
    /// only up to `max_distance`; `None` when nothing is that close.
    pub fn distance(&self, q: &Config, max_distance: Real) -> Option<(usize, Real)> {
        let aabb = self.part.shape.compute_aabb(q).loosened(max_distance);
        self.obstacles_near(&aabb)
            .filter_map(|i| {
                let d = self.distance_to(q, i, max_distance)?;
                (d <= max_distance).then_some((i, d))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The distance from the part at `q` to obstacle `i`'s surface (0 when
    /// they intersect), if it is at most `max_distance`.
    pub fn distance_to(&self, q: &Config, i: usize, max_distance: Real) -> Option<Real> {
        let o = &self.obstacles[i];
        if self.contained(q, &self.part.shape.compute_aabb(q), o) {
            return Some(0.0);
        }
        let relative = o.pose.inv_mul(q);
        mesh_pair::closest(&self.part.tree, &relative, &o.solid.tree, max_distance)
            .map(|p| p.distance as Real)
    }
}

fn to_v(p: &Point3<Real>) -> td::V {
    td::V::new(p.x as f64, p.y as f64, p.z as f64)
}

fn to_point(v: &td::V) -> Point3<Real> {
    Point3::new(v.x as Real, v.y as Real, v.z as Real)
}

fn triangle(m: &ObbTree, i: u32) -> td::Tri {
    m.triangle(i).map(|p| to_v(&p))
}

/// The outward normal of the feature of `o` closest to the part (in `o`'s
/// frame): the touched face's normal, or on an edge or a corner farther than
/// [`FEATURE_GAP`] the direction to the part. Faces of surfaces (which have
/// no outside) are turned towards the part.
fn feature_normal(o: &Obstacle, pair: &mesh_pair::ClosestPair, centre: &td::V) -> Vector3<Real> {
    let t = triangle(&o.solid.tree, pair.triangles.1);
    let to_part = pair.on_a - pair.on_b;
    let on_face = barycentric(&t, &pair.on_b).iter().all(|&w| w > 1.0e-6);
    let n = match td::normal(&t) {
        Some(n) if on_face || pair.distance <= FEATURE_GAP as f64 => {
            let side = if pair.distance > TIE {
                n.dot(&to_part)
            } else {
                n.dot(&(centre - pair.on_b))
            };
            if o.solid.closed || side >= 0.0 {
                n
            } else {
                -n
            }
        }
        _ if pair.distance > 0.0 => to_part / pair.distance,
        _ => td::V::z(),
    };
    Vector3::new(n.x as Real, n.y as Real, n.z as Real)
}

/// The barycentric weights of `p` (on the plane of `t`) in `t`.
fn barycentric(t: &td::Tri, p: &td::V) -> [f64; 3] {
    let (v0, v1, v2) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let (d00, d01, d11) = (v0.dot(&v0), v0.dot(&v1), v1.dot(&v1));
    let (d20, d21) = (v2.dot(&v0), v2.dot(&v1));
    let denom = d00 * d11 - d01 * d01;
    if denom.abs() < 1e-30 {
        return [0.0; 3];
    }
    let v = (d11 * d20 - d01 * d21) / denom;
    let w = (d00 * d21 - d01 * d20) / denom;
    [1.0 - v - w, v, w]
}

/// A world of axis-aligned boxes (full sizes, centres) around a 0.1 m cube,
/// for the unit tests of the queries built on worlds (here and in the
/// arm's distance field).
pub fn boxes(specs: &[([Real; 3], [Real; 3])]) -> CollisionWorld {
    let obstacles = specs
        .iter()
        .enumerate()
        .map(|(i, (size, at))| {
            Obstacle::new(
                format!("box {i}"),
                Solid::cuboid(*size),
                Isometry3::translation(at[0], at[1], at[2]),
            )
        })
        .collect();
    CollisionWorld::new(Solid::cuboid([0.1, 0.1, 0.1]), obstacles)
}
