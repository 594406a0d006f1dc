//! The boundary of a union of boxes, and the depth of a point inside it.
//!
//! Scenes build walls as piles of boxes: a tube from four blocks, a plate
//! with a hole from four pieces. Inside such a pile the depth of a point is
//! its distance to the pile's boundary, which is not the boundary of any one
//! box: a box's face is boundary only where no other box covers it, and a
//! face can be covered over part of its area (the underside of a tube's top
//! block, covered by the side blocks except over the channel). Measuring to
//! the foot of the perpendicular on uncovered faces only, and else to a far
//! face, overstates the depth near such a channel edge by the size of the
//! box, and a haptic proxy pushed out along that depth is thrown through the
//! wall.
//!
//! So every face of every box is kept with the parts other boxes cover cut
//! out, in the face's own plane (convex polygons: a rectangle clipped by a
//! box). The nearest uncovered point of a face to a point is then either the
//! foot of the perpendicular, a foot on an edge of the uncovered region, or a
//! corner of it; all three kinds are tried. Closed meshes also cover faces,
//! tested point by point; the meshes' own surfaces are not cut (the distance
//! field's documentation says so).

use parry3d::bounding_volume::Aabb;

use hrrtc_core::geometry::collision::{CollisionWorld, Obstacle};
use hrrtc_core::na::{
    Isometry3, Matrix3, Point2, Point3, Rotation3, UnitQuaternion, Vector2, Vector3,
};
use hrrtc_core::Real;

/// How far off a face a point is taken to test what covers the face
/// (metres): below any wall's thickness, above f32 rounding at metre scale.
/// This and the tolerances below are set for scenes a few metres across, as
/// hrrtc's are; a box crossing a face at a grazing angle θ is clipped off by
/// about this much times cot θ.
const FACE_NUDGE: Real = 1.0e-4;
/// How far a point on an edge of a face's uncovered region is moved off the
/// edge, in the face's plane, to test which side is uncovered (metres).
const EDGE_NUDGE: Real = 1.0e-5;
/// A point this close to a covered part counts as covered (metres): the
/// covered parts are clipped in f32, so a box that covers a whole face may
/// leave it uncovered strips this thin, and two boxes that meet on a face a
/// seam.
const COVER_TOLERANCE: Real = 1.0e-6;
/// Covered polygons with less area than this (m²) are slivers of boxes that
/// only touch a face along an edge.
const MIN_AREA: Real = 1.0e-10;

/// The faces of a world's boxes with what covers them.
pub struct UnionBoundary {
    faces: Vec<Face>,
    /// The faces of obstacle i are `faces[first[i]..first[i + 1]]`.
    first: Vec<usize>,
}

/// One face of a box: a rectangle in its own frame (origin at its centre,
/// z along the outward normal).
struct Face {
    frame: Isometry3<Real>,
    half: Vector2<Real>,
    /// The parts other boxes cover, convex, counter-clockwise.
    covers: Vec<Vec<Point2<Real>>>,
    /// The closed meshes whose boxes reach the face.
    meshes: Vec<usize>,
    /// Every edge of the rectangle and of the covered parts, with the
    /// direction in which its uncovered side would be.
    edges: Vec<(Point2<Real>, Point2<Real>, Vector2<Real>)>,
    /// The corners of the uncovered region.
    corners: Vec<Point2<Real>>,
}

impl UnionBoundary {
    pub fn new(world: &CollisionWorld) -> UnionBoundary {
        let obstacles = &world.obstacles;
        let mut faces = Vec::new();
        let mut first = vec![0];
        for o in obstacles {
            if let Some(c) = o.solid.shape.as_cuboid() {
                for axis in 0..3 {
                    for side in [1.0, -1.0] {
                        faces.push(Face::new(world, o, &c.half_extents, axis, side));
                    }
                }
            }
            first.push(faces.len());
        }
        UnionBoundary { faces, first }
    }

    /// The distance from `p` to the nearest uncovered point of a box face,
    /// or infinity when there is none. Faces that cannot beat `bound` are
    /// skipped, so a caller with an upper bound pays only for the faces
    /// near `p`.
    pub fn distance(&self, world: &CollisionWorld, p: &Point3<Real>, bound: Real) -> Real {
        let obstacles = &world.obstacles;
        let mut best = bound;
        // The faces of the boxes holding p first: they give a bound that
        // limits the search to the obstacles within it.
        for (i, o) in obstacles.iter().enumerate() {
            if box_contains(o, p) {
                best = self.faces_of(i, obstacles, p, best);
            }
        }
        if best.is_finite() {
            let reach = Aabb::new(p - Vector3::repeat(best), p + Vector3::repeat(best));
            for i in world.obstacles_near(&reach) {
                best = self.faces_of(i, obstacles, p, best);
            }
        } else {
            for i in 0..obstacles.len() {
                best = self.faces_of(i, obstacles, p, best);
            }
        }
        best
    }

    fn faces_of(&self, i: usize, obstacles: &[Obstacle], p: &Point3<Real>, best: Real) -> Real {
        self.faces[self.first[i]..self.first[i + 1]]
            .iter()
            .fold(best, |best, f| f.distance(obstacles, p, best))
    }
}

fn box_contains(o: &Obstacle, p: &Point3<Real>) -> bool {
    o.solid.shape.as_cuboid().is_some_and(|c| {
        let l = o.pose.inverse_transform_point(p);
        (l.coords.abs() - c.half_extents).max() <= 0.0
    })
}

impl Face {
    fn new(
        world: &CollisionWorld,
        o: &Obstacle,
        h: &Vector3<Real>,
        axis: usize,
        side: Real,
    ) -> Face {
        // A right-handed frame (u, v, n) whatever the side.
        let (mut a, mut b) = ((axis + 1) % 3, (axis + 2) % 3);
        if side < 0.0 {
            std::mem::swap(&mut a, &mut b);
        }
        let unit = |k: usize| Vector3::ith(k, 1.0);
        let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            unit(a),
            unit(b),
            unit(axis) * side,
        ]));
        let local = Isometry3::from_parts(
            (unit(axis) * (side * h[axis])).into(),
            UnitQuaternion::from_rotation_matrix(&rotation),
        );
        let frame = o.pose * local;
        let half = Vector2::new(h[a], h[b]);
        let rectangle = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(x, y)| Point2::new(x * half.x, y * half.y));

        // What covers the face: every other solid just outside it.
        let lifted: Vec<Point3<Real>> = rectangle
            .iter()
            .map(|c| frame * Point3::new(c.x, c.y, FACE_NUDGE))
            .collect();
        let mut reach = Aabb::from_points(lifted.iter().copied());
        reach.mins -= Vector3::repeat(FACE_NUDGE);
        reach.maxs += Vector3::repeat(FACE_NUDGE);
        let mut covers = Vec::new();
        let mut meshes = Vec::new();
        for j in world.obstacles_near(&reach) {
            let other = &world.obstacles[j];
            if std::ptr::eq(other, o) {
                continue;
            }
            if let Some(c) = other.solid.shape.as_cuboid() {
                let inside: Vec<Point3<Real>> = lifted
                    .iter()
                    .map(|x| other.pose.inverse_transform_point(x))
                    .collect();
                let clipped = clip_to_box(inside, &c.half_extents);
                let flat: Vec<Point2<Real>> = clipped
                    .iter()
                    .map(|l| {
                        let x = frame.inverse_transform_point(&(other.pose * l));
                        Point2::new(x.x, x.y)
                    })
                    .collect();
                if let Some(poly) = counter_clockwise(flat) {
                    covers.push(poly);
                }
            } else if other.solid.closed {
                meshes.push(j);
            }
        }

        let mut edges = Vec::new();
        for k in 0..4 {
            let (p, q) = (rectangle[k], rectangle[(k + 1) % 4]);
            edges.push((p, q, left(&(q - p))));
        }
        for poly in &covers {
            for k in 0..poly.len() {
                let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
                edges.push((p, q, -left(&(q - p))));
            }
        }
        let mut face = Face {
            frame,
            half,
            covers,
            meshes,
            edges,
            corners: Vec::new(),
        };
        face.corners = face.find_corners(&world.obstacles);
        face
    }

    /// The vertices of the arrangement of edges that touch the uncovered
    /// region: every point where two edges meet (the rectangle's and the
    /// covers' own corners among them), kept when a point just off it is
    /// uncovered. The points tried lie around it and on the bisectors of the
    /// two edges, so an uncovered wedge however sharp is found.
    fn find_corners(&self, obstacles: &[Obstacle]) -> Vec<Point2<Real>> {
        let around: Vec<Vector2<Real>> = (0..8)
            .map(|k| {
                let t = k as Real * std::f32::consts::FRAC_PI_4;
                Vector2::new(t.cos(), t.sin())
            })
            .collect();
        let mut corners: Vec<Point2<Real>> = Vec::new();
        for (i, e) in self.edges.iter().enumerate() {
            for f in &self.edges[i + 1..] {
                let Some(x) = crossing(e.0, e.1, f.0, f.1) else {
                    continue;
                };
                if corners.iter().any(|c| (c - x).norm() < COVER_TOLERANCE) {
                    continue;
                }
                let (r, t) = ((e.1 - e.0).normalize(), (f.1 - f.0).normalize());
                let bisectors = [r + t, r - t, -r + t, -r - t];
                let exposed = around
                    .iter()
                    .chain(bisectors.iter())
                    .filter_map(|d| d.try_normalize(1.0e-6))
                    .any(|d| !self.covered(obstacles, &(x + d * EDGE_NUDGE)));
                if exposed {
                    corners.push(x);
                }
            }
        }
        corners
    }

    /// Whether the face point `y` is off the face or under another solid.
    fn covered(&self, obstacles: &[Obstacle], y: &Point2<Real>) -> bool {
        if y.x.abs() > self.half.x || y.y.abs() > self.half.y {
            return true;
        }
        let in_cover = self.covers.iter().any(|poly| {
            (0..poly.len()).all(|k| {
                let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
                let d = q - p;
                cross(&d, &(y - p)) >= -COVER_TOLERANCE * d.norm()
            })
        });
        in_cover
            || self.meshes.iter().any(|&j| {
                let o = &obstacles[j];
                let x = self.frame * Point3::new(y.x, y.y, FACE_NUDGE);
                o.solid.contains_point(&o.pose, &x)
            })
    }

    /// The distance from `p` to the face's uncovered region if below `best`,
    /// else `best`.
    fn distance(&self, obstacles: &[Obstacle], p: &Point3<Real>, best: Real) -> Real {
        let l = self.frame.inverse_transform_point(p);
        let h2 = l.z * l.z;
        let y0 = Point2::new(l.x, l.y);
        // The rectangle itself is no nearer than this.
        let off = Vector2::new(
            (l.x.abs() - self.half.x).max(0.0),
            (l.y.abs() - self.half.y).max(0.0),
        );
        if h2 + off.norm_squared() >= best * best {
            return best;
        }
        if off == Vector2::zeros() && !self.covered(obstacles, &y0) {
            return l.z.abs().min(best);
        }
        let mut best2 = best * best;
        for (a, b, out) in &self.edges {
            let foot = closest_on_segment(&y0, a, b);
            let d2 = h2 + (y0 - foot).norm_squared();
            if d2 < best2 && !self.covered(obstacles, &(foot + out * EDGE_NUDGE)) {
                best2 = d2;
            }
        }
        for c in &self.corners {
            best2 = best2.min(h2 + (y0 - c).norm_squared());
        }
        best2.sqrt().min(best)
    }
}

/// Sutherland–Hodgman: the part of a convex polygon inside the box
/// |x_k| ≤ h_k (its own frame).
fn clip_to_box(mut poly: Vec<Point3<Real>>, h: &Vector3<Real>) -> Vec<Point3<Real>> {
    for k in 0..3 {
        for side in [1.0, -1.0] {
            // Inside where side·x_k ≤ h_k.
            let inside = |x: &Point3<Real>| h[k] - side * x[k];
            let mut out = Vec::with_capacity(poly.len() + 1);
            for i in 0..poly.len() {
                let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                let (dp, dq) = (inside(&p), inside(&q));
                if dp >= 0.0 {
                    out.push(p);
                }
                if (dp >= 0.0) != (dq >= 0.0) {
                    let t = dp / (dp - dq);
                    out.push(p + (q - p) * t);
                }
            }
            poly = out;
            if poly.is_empty() {
                return poly;
            }
        }
    }
    poly
}

/// The polygon counter-clockwise without repeated vertices, or `None` for a
/// sliver.
fn counter_clockwise(mut poly: Vec<Point2<Real>>) -> Option<Vec<Point2<Real>>> {
    poly.dedup_by(|a, b| (*a - *b).norm() < COVER_TOLERANCE);
    while poly.len() > 1 && (poly[0] - poly[poly.len() - 1]).norm() < COVER_TOLERANCE {
        poly.pop();
    }
    if poly.len() < 3 {
        return None;
    }
    let area: Real = (0..poly.len())
        .map(|k| cross(&poly[k].coords, &poly[(k + 1) % poly.len()].coords))
        .sum::<Real>()
        / 2.0;
    if area.abs() < MIN_AREA {
        return None;
    }
    if area < 0.0 {
        poly.reverse();
    }
    Some(poly)
}

fn cross(a: &Vector2<Real>, b: &Vector2<Real>) -> Real {
    a.x * b.y - a.y * b.x
}

/// `d` turned a quarter turn counter-clockwise, unit length.
fn left(d: &Vector2<Real>) -> Vector2<Real> {
    Vector2::new(-d.y, d.x)
        .try_normalize(1.0e-12)
        .unwrap_or_default()
}

fn closest_on_segment(y: &Point2<Real>, a: &Point2<Real>, b: &Point2<Real>) -> Point2<Real> {
    let d = b - a;
    let len2 = d.norm_squared();
    if len2 <= 0.0 {
        return *a;
    }
    a + d * ((y - a).dot(&d) / len2).clamp(0.0, 1.0)
}

/// Where segments ab and cd cross, if they do (not parallel).
fn crossing(
    a: Point2<Real>,
    b: Point2<Real>,
    c: Point2<Real>,
    d: Point2<Real>,
) -> Option<Point2<Real>> {
    let (r, s) = (b - a, d - c);
    let denom = cross(&r, &s);
    if denom.abs() < 1.0e-12 {
        return None;
    }
    let t = cross(&(c - a), &s) / denom;
    let u = cross(&(c - a), &r) / denom;
    // Edges that share an end meet there, whatever f32 makes of t and u.
    let on = |v: Real| (-1.0e-5..=1.0 + 1.0e-5).contains(&v);
    (on(t) && on(u)).then(|| a + r * t.clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::geometry::collision::boxes as world;
    use hrrtc_core::rng::Rng;

    /// A tube along x (|x| ≤ 0.2) with a 6 cm square channel, from four
    /// blocks the way the narrow-tunnels scene builds it (top and bottom
    /// span the whole width, the sides fit between them).
    fn tube() -> CollisionWorld {
        world(&[
            ([0.4, 0.52, 0.23], [0.0, 0.0, 0.145]),
            ([0.4, 0.52, 0.23], [0.0, 0.0, -0.145]),
            ([0.4, 0.23, 0.06], [0.0, -0.145, 0.0]),
            ([0.4, 0.23, 0.06], [0.0, 0.145, 0.0]),
        ])
    }

    /// The depth inside the tube's walls, from its shape: the distance to
    /// the channel (a square in y, z), to the ends, or to the outer faces.
    fn tube_depth(p: &Point3<Real>) -> Real {
        let dy = (p.y.abs() - 0.03).max(0.0);
        let dz = (p.z.abs() - 0.03).max(0.0);
        let channel = (dy * dy + dz * dz).sqrt();
        let ends = 0.2 - p.x.abs();
        let outer = (0.26 - p.y.abs()).min(0.26 - p.z.abs());
        channel.min(ends).min(outer)
    }

    #[test]
    fn depth_in_a_tube_wall_is_the_distance_to_the_channel() {
        let w = tube();
        let b = UnionBoundary::new(&w);
        let mut rng = Rng::new(7);
        let mut checked = 0;
        for _ in 0..20_000 {
            let p = Point3::new(
                rng.range(-0.19, 0.19),
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
            );
            if p.y.abs() <= 0.03 && p.z.abs() <= 0.03 {
                continue; // in the channel
            }
            checked += 1;
            let want = tube_depth(&p);
            let got = b.distance(&w, &p, Real::INFINITY);
            assert!((got - want).abs() < 1.0e-5, "{p:?}: {got} vs {want}");
        }
        assert!(checked > 15_000);
    }

    #[test]
    fn a_point_just_inside_a_channel_edge_is_shallow() {
        // 1 mm into the top block and 1 mm past the side block's channel
        // face: 1.4 mm from the channel's corner edge, not 0.2 m from the
        // tube's end.
        let w = tube();
        let b = UnionBoundary::new(&w);
        let d = b.distance(&w, &Point3::new(0.0, 0.031, 0.031), Real::INFINITY);
        assert!((d - 0.001 * std::f32::consts::SQRT_2).abs() < 1.0e-5, "{d}");
    }

    #[test]
    fn a_face_covered_by_two_abutting_boxes_has_no_seam() {
        // A 2 cm slab on top of two abutting blocks: the slab's underside is
        // covered all over, by two boxes meeting at y = 0.
        let w = world(&[
            ([0.2, 0.2, 0.02], [0.0, 0.0, 0.01]),
            ([0.2, 0.1, 0.1], [0.0, -0.05, -0.05]),
            ([0.2, 0.1, 0.1], [0.0, 0.05, -0.05]),
        ]);
        let b = UnionBoundary::new(&w);
        // Just under the seam, 3 cm down: the top is 5 cm away.
        let d = b.distance(&w, &Point3::new(0.0, 0.0, -0.03), Real::INFINITY);
        assert!((d - 0.05).abs() < 1.0e-5, "{d}");
    }

    #[test]
    fn a_sharp_uncovered_wedge_is_found_at_its_apex() {
        use hrrtc_core::geometry::collision::{Obstacle, Solid};
        // The top face of a slab (z = 0) covered by two turned boxes except
        // for a 20° wedge from the origin between 12.5° and 32.5°, which no
        // one of eight directions 45° apart looks into.
        let deg = |d: Real| d.to_radians();
        let placed =
            |solid: Solid, pose: Isometry3<Real>, name: &str| Obstacle::new(name, solid, pose);
        let turned = |angle: Real, side: Real| {
            let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg(angle));
            Isometry3::from_parts((r * Vector3::new(0.0, 0.5 * side, 0.05)).into(), r)
        };
        let world = CollisionWorld::new(
            Solid::cuboid([0.1, 0.1, 0.1]),
            vec![
                placed(
                    Solid::cuboid([0.2, 0.2, 0.1]),
                    Isometry3::translation(0.0, 0.0, -0.05),
                    "slab",
                ),
                placed(Solid::cuboid([2.0, 1.0, 0.1]), turned(32.5, 1.0), "left"),
                placed(Solid::cuboid([2.0, 1.0, 0.1]), turned(12.5, -1.0), "right"),
            ],
        );
        let b = UnionBoundary::new(&world);
        // 1 mm under the face, 1 cm behind the apex: the apex is the
        // nearest way out.
        let p = Point3::new(-0.01, 0.0, -0.001);
        let want = (0.01f32 * 0.01 + 0.001 * 0.001).sqrt();
        let got = b.distance(&world, &p, Real::INFINITY);
        assert!((got - want).abs() < 1.0e-5, "{got} vs {want}");
    }

    #[test]
    fn clipping_keeps_the_overlap() {
        let square = vec![
            Point3::new(-1.0, -1.0, 0.0),
            Point3::new(1.0, -1.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(-1.0, 1.0, 0.0),
        ];
        let clipped = clip_to_box(square.clone(), &Vector3::new(0.5, 2.0, 1.0));
        let flat: Vec<_> = clipped.iter().map(|p| Point2::new(p.x, p.y)).collect();
        let poly = counter_clockwise(flat).unwrap();
        let area: Real = (0..poly.len())
            .map(|k| cross(&poly[k].coords, &poly[(k + 1) % poly.len()].coords))
            .sum::<Real>()
            / 2.0;
        assert!((area - 2.0).abs() < 1.0e-5, "{area}");
        assert!(clip_to_box(square, &Vector3::new(0.5, 0.5, 0.0)).len() >= 3);
        let away = vec![
            Point3::new(3.0, 3.0, 0.0),
            Point3::new(4.0, 3.0, 0.0),
            Point3::new(4.0, 4.0, 0.0),
        ];
        assert!(clip_to_box(away, &Vector3::new(1.0, 1.0, 1.0)).is_empty());
    }
}
