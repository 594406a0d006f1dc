//! Queries between two triangle meshes by one traversal of both trees.
//!
//! parry3d's composite–composite queries search the second mesh's tree once
//! for every triangle of the first whose box meets it: on two interlocked
//! parts of a thousand triangles each that is hundreds of searches per
//! check. Here both trees of oriented boxes ([`ObbTree`]) are descended
//! together: a pair of nodes is opened only if the first node's box, moved
//! into the second mesh's frame, comes within the margin of the second's,
//! so the work follows the region where the surfaces meet. Leaves are
//! tested exactly ([`crate::geometry::triangle_distance`]).
//!
//! `pose` always places mesh `a` in the frame of mesh `b`.

use std::cell::Cell;

use crate::geometry::obb_tree::ObbTree;
use crate::geometry::triangle_distance::{self as td, Tri, V};
use crate::na::{Isometry3, Point3};
use crate::Real;

/// The closest pair of triangles of two meshes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestPair {
    /// Triangle of `a`, and of `b`.
    pub triangles: (u32, u32),
    /// Closest points, in `b`'s frame: on `a`, on `b`.
    pub on_a: V,
    pub on_b: V,
    /// Their distance (0 when the meshes intersect).
    pub distance: f64,
}

fn corners(m: &ObbTree, i: u32, pose: Option<&Isometry3<Real>>) -> Tri {
    let at = |p: Point3<Real>| {
        let p = pose.map_or(p, |q| q * p);
        V::new(p.x as f64, p.y as f64, p.z as f64)
    };
    m.triangle(i).map(at)
}

fn parts(pose: &Isometry3<Real>) -> (crate::na::Matrix3<Real>, crate::na::Vector3<Real>) {
    (
        *pose.rotation.to_rotation_matrix().matrix(),
        pose.translation.vector,
    )
}

/// Whether some triangle of `a` comes within `margin` of one of `b` (for
/// `margin` 0: whether the surfaces intersect or touch).
pub fn within(a: &ObbTree, pose: &Isometry3<Real>, b: &ObbTree, margin: Real) -> bool {
    let (r, t) = parts(pose);
    let m = margin as f64;
    // Nearest first: a pair within the margin, if there is one, is found
    // sooner; the answer does not depend on the order.
    a.nearest_pairs(&r, &t, b, &|| margin, &mut |i, j| {
        td::within(&corners(a, i, Some(pose)), &corners(b, j, None), m)
    })
}

/// The closest pair of triangles of `a` and `b` no farther apart than
/// `max_distance`, if any.
pub fn closest(
    a: &ObbTree,
    pose: &Isometry3<Real>,
    b: &ObbTree,
    max_distance: Real,
) -> Option<ClosestPair> {
    let (r, t) = parts(pose);
    // Pairs of boxes farther apart than the best pair so far are pruned
    // (the bound kept in f64, and rounded up for the boxes' f32 test).
    let bound = Cell::new(max_distance as f64);
    let mut best: Option<ClosestPair> = None;
    a.nearest_pairs(
        &r,
        &t,
        b,
        &|| (bound.get() as Real).next_up(),
        &mut |i, j| {
            let (s, t) = (corners(a, i, Some(pose)), corners(b, j, None));
            // A pair that cannot beat the best so far (it must be strictly
            // closer) is not measured: on two faces lying flat on each other
            // every pair ties, and this skips the thousands of exact
            // distances that cannot change the answer.
            let lower = td::lower_bound(&s, &t);
            if lower > bound.get() || best.is_some_and(|p| lower >= p.distance) {
                return false;
            }
            let (d, on_a, on_b) = td::distance(&s, &t);
            if d <= bound.get() && best.is_none_or(|p| d < p.distance) {
                best = Some(ClosestPair {
                    triangles: (i, j),
                    on_a,
                    on_b,
                    distance: d,
                });
                bound.set(d);
            }
            d == 0.0
        },
    );
    best
}

/// Every pair of triangles of `a` and `b` no farther apart than
/// `max_distance`.
pub fn within_pairs(
    a: &ObbTree,
    pose: &Isometry3<Real>,
    b: &ObbTree,
    max_distance: Real,
) -> Vec<ClosestPair> {
    let (r, t) = parts(pose);
    let mut out = Vec::new();
    a.pairs(&r, &t, b, &|| max_distance, &mut |i, j| {
        let (s, t) = (corners(a, i, Some(pose)), corners(b, j, None));
        if td::lower_bound(&s, &t) > max_distance as f64 {
            return false;
        }
        let (d, on_a, on_b) = td::distance(&s, &t);
        if d <= max_distance as f64 {
            out.push(ClosestPair {
                triangles: (i, j),
                on_a,
                on_b,
                distance: d,
            });
        }
        false
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Mesh;
    use crate::na::{Translation3, UnitQuaternion, Vector3};
    use parry3d::query;
    use parry3d::shape::TriMesh;

    fn trimesh(m: &Mesh) -> TriMesh {
        TriMesh::new(m.vertices.clone(), m.triangles.clone()).unwrap()
    }

    fn tree(m: &Mesh) -> ObbTree {
        ObbTree::new(&m.vertices, &m.triangles)
    }

    /// A bumpy sphere-like mesh of about `2 n²` triangles.
    fn ball(n: u32, r: Real) -> Mesh {
        let mut vertices = Vec::new();
        for i in 0..=n {
            for j in 0..n {
                let th = std::f32::consts::PI * i as Real / n as Real;
                let ph = 2.0 * std::f32::consts::PI * j as Real / n as Real;
                let rr = r * (1.0 + 0.1 * (5.0 * ph).sin() * th.sin());
                vertices.push(Point3::new(
                    rr * th.sin() * ph.cos(),
                    rr * th.sin() * ph.sin(),
                    rr * th.cos(),
                ));
            }
        }
        let mut triangles = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let k = |i: u32, j: u32| i * n + j % n;
                triangles.push([k(i, j), k(i + 1, j), k(i + 1, j + 1)]);
                triangles.push([k(i, j), k(i + 1, j + 1), k(i, j + 1)]);
            }
        }
        let mut m = Mesh {
            vertices,
            triangles,
        };
        m.weld();
        m
    }

    #[test]
    fn agrees_with_parry_on_random_poses() {
        let (ma, mb) = (ball(16, 0.1), ball(20, 0.12));
        let (pa, pb) = (trimesh(&ma), trimesh(&mb));
        let (a, b) = (tree(&ma), tree(&mb));
        let mut rng = crate::rng::Rng::new(3);
        let (mut hits, mut near, mut parry_off) = (0, 0, 0);
        for k in 0..400 {
            let t = Vector3::new(
                rng.range(-0.3, 0.3),
                rng.range(-0.3, 0.3),
                rng.range(-0.3, 0.3),
            );
            let r = UnitQuaternion::from_scaled_axis(Vector3::new(
                rng.range(-3.0, 3.0),
                rng.range(-3.0, 3.0),
                rng.range(-3.0, 3.0),
            ));
            let pose = Isometry3::from_parts(Translation3::from(t), r);
            let id = Isometry3::identity();
            let d = query::distance(&pose, &pa, &id, &pb).unwrap();
            let hit = within(&a, &pose, &b, 0.0);
            assert_eq!(hit, d == 0.0, "distance {d}");
            let m = 0.02;
            // parry's distance is GJK-accurate to about a micrometre.
            if (d - m).abs() > 1e-5 {
                assert_eq!(within(&a, &pose, &b, m), d <= m, "distance {d}");
            }
            let c = closest(&a, &pose, &b, 0.5);
            let off = c.is_some_and(|c| (c.distance as Real - d).abs() >= 5e-5);
            if k % 20 == 0 || off {
                // Against every pair of triangles.
                let brute = (0..a.len() as u32)
                    .flat_map(|i| (0..b.len() as u32).map(move |j| (i, j)))
                    .map(|(i, j)| {
                        td::distance(&corners(&a, i, Some(&pose)), &corners(&b, j, None)).0
                    })
                    .fold(f64::INFINITY, f64::min);
                let full = closest(&a, &pose, &b, 1.0).map_or(f64::INFINITY, |c| c.distance);
                assert!((full - brute).abs() < 1e-12, "{full} vs {brute}, parry {d}");
                parry_off += off as u32;
            } else {
                // parry's GJK stops near the minimum, from above.
                match c {
                    Some(c) => assert!(
                        (c.distance as Real - d).abs() < 5e-5,
                        "{} vs {d}",
                        c.distance
                    ),
                    None => assert!(d > 0.5),
                }
            }
            hits += hit as u32;
            near += (d > 0.0 && d <= m) as u32;
        }
        // Both kinds of case were exercised.
        assert!(hits > 20 && near > 10, "{hits} hits, {near} near");
        assert!(parry_off < 20, "parry3d disagreed {parry_off} times");
    }
}
