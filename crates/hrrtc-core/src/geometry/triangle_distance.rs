//! The exact distance between two triangles, and the closest points.
//!
//! Two triangles that do not intersect are closest at a vertex of one and
//! the face of the other, or at an edge of each; two that intersect have an
//! edge of one piercing the other (or touch, where those distances are
//! zero). So six segment–triangle tests, six point–triangle and nine
//! segment–segment distances decide every case, degenerate triangles
//! included. The closest-point routines follow Ericson, *Real-Time Collision
//! Detection* (2005), sections 5.1.5 and 5.1.9. Computed in f64: the gaps
//! that matter are micrometres at metre coordinates.

use crate::na::Vector3;

pub type V = Vector3<f64>;

/// A triangle's corners.
pub type Tri = [V; 3];

/// Below this squared length (m²) a triangle's normal or a segment is
/// degenerate.
const TINY: f64 = 1.0e-24;

/// The closest point of triangle `t` to `p`.
pub fn closest_on_triangle(p: &V, t: &Tri) -> V {
    let [a, b, c] = t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 && (d4 - d3) + (d5 - d6) > 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let sum = va + vb + vc;
    if sum.abs() < TINY {
        // Degenerate (all corners on a line): the nearest of its edges.
        return [(a, b), (b, c), (c, a)]
            .into_iter()
            .map(|(s, e)| closest_on_segments(p, p, s, e).1)
            .min_by(|x, y| (x - p).norm_squared().total_cmp(&(y - p).norm_squared()))
            .unwrap_or(*a);
    }
    a + ab * (vb / sum) + ac * (vc / sum)
}

/// The closest points of segments [p1, q1] and [p2, q2].
pub fn closest_on_segments(p1: &V, q1: &V, p2: &V, q2: &V) -> (V, V) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let (s, t);
    if a <= TINY && e <= TINY {
        return (*p1, *p2);
    }
    if a <= TINY {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= TINY {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let s0 = if denom > TINY * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    (p1 + d1 * s, p2 + d2 * t)
}

/// Where segment [p, q] crosses triangle `t`, if it does.
fn segment_hits(p: &V, q: &V, t: &Tri) -> Option<V> {
    let [a, b, c] = t;
    let n = (b - a).cross(&(c - a));
    if n.norm_squared() < TINY {
        return None;
    }
    let (dp, dq) = ((p - a).dot(&n), (q - a).dot(&n));
    if (dp > 0.0 && dq > 0.0) || (dp < 0.0 && dq < 0.0) || dp == dq {
        return None;
    }
    let x = p + (q - p) * (dp / (dp - dq));
    // Inside when x is on the inner side of all three edges.
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|(s, e)| (*e - *s).cross(&(x - *s)).dot(&n) >= 0.0);
    inside.then_some(x)
}

/// The unit normal of `t`, or `None` for a degenerate triangle.
pub fn normal(t: &Tri) -> Option<V> {
    let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
    (n.norm_squared() >= TINY).then(|| n.normalize())
}

/// How far the plane of `t` keeps all of `u` on one side: the height of
/// `u`'s nearest corner, or 0 when `u` has corners on both sides (or `t`
/// no plane).
fn plane_height(t: &Tri, u: &Tri) -> f64 {
    let Some(n) = normal(t) else {
        return 0.0;
    };
    let h = u.map(|p| (p - t[0]).dot(&n));
    if h.iter().all(|&x| x > 0.0) {
        h.iter().copied().fold(f64::INFINITY, f64::min)
    } else if h.iter().all(|&x| x < 0.0) {
        -h.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    } else {
        0.0
    }
}

/// The distance between `s` and `t` and their closest points (on `s`, on
/// `t`); intersecting triangles give 0 at a point of both.
pub fn distance(s: &Tri, t: &Tri) -> (f64, V, V) {
    let edges = |x: &Tri| [(x[0], x[1]), (x[1], x[2]), (x[2], x[0])];
    for (p, q) in edges(s) {
        if let Some(x) = segment_hits(&p, &q, t) {
            return (0.0, x, x);
        }
    }
    for (p, q) in edges(t) {
        if let Some(x) = segment_hits(&p, &q, s) {
            return (0.0, x, x);
        }
    }
    let mut best = (f64::INFINITY, s[0], t[0]);
    let mut offer = |a: V, b: V| {
        let d = (a - b).norm_squared();
        if d < best.0 {
            best = (d, a, b);
        }
    };
    for p in s {
        offer(*p, closest_on_triangle(p, t));
    }
    for p in t {
        offer(closest_on_triangle(p, s), *p);
    }
    for (p1, q1) in edges(s) {
        for (p2, q2) in edges(t) {
            let (a, b) = closest_on_segments(&p1, &q1, &p2, &q2);
            offer(a, b);
        }
    }
    (best.0.sqrt(), best.1, best.2)
}

/// A lower bound on the distance between `s` and `t`, cheap beside
/// [`distance`]: the widest gap between their shadows
/// on three axes, each triangle's normal and the line through their
/// centroids (0 when every shadow overlaps).
///
/// The normals make it exact for two parallel faces lying over each other,
/// as a part lying flat on a CAD face has by the thousand. The centroids'
/// line makes it nearly exact for two long slivers side by side, as a peg's
/// wall has beside a hole's: their boxes, and the planes of both, pass
/// pairs millimetres farther apart than the closest.
pub fn lower_bound(s: &Tri, t: &Tri) -> f64 {
    let centroid = |x: &Tri| (x[0] + x[1] + x[2]) / 3.0;
    let axis = centroid(t) - centroid(s);
    let length = axis.norm();
    let along = if length > 0.0 {
        let u = axis / length;
        let far_s = s
            .iter()
            .map(|p| p.dot(&u))
            .fold(f64::NEG_INFINITY, f64::max);
        let near_t = t.iter().map(|p| p.dot(&u)).fold(f64::INFINITY, f64::min);
        near_t - far_s
    } else {
        0.0
    };
    plane_gap(s, t).max(along)
}

/// How far the nearer of the two planes of `s` and `t` keeps the other
/// triangle's corners on one side (0 when neither plane does): a lower
/// bound on their distance.
pub fn plane_gap(s: &Tri, t: &Tri) -> f64 {
    plane_height(t, s).max(plane_height(s, t))
}

/// Whether `s` and `t` come within `margin` of each other (touching counts).
pub fn within(s: &Tri, t: &Tri, margin: f64) -> bool {
    // The planes first, one at a time: either may tell the pair apart
    // without the other or the exact distance.
    if plane_height(s, t) > margin || plane_height(t, s) > margin {
        return false;
    }
    distance(s, t).0 <= margin
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> V {
        V::new(x, y, z)
    }

    fn unit() -> Tri {
        [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)]
    }

    #[test]
    fn face_vertex_edge_and_crossing_cases() {
        let t = unit();
        // A vertex 1 µm above the face.
        let above = [v(0.2, 0.2, 1e-6), v(0.3, 0.2, 1.0), v(0.2, 0.3, 1.0)];
        let (d, _, q) = distance(&above, &t);
        assert!((d - 1e-6).abs() < 1e-12, "{d}");
        assert!((q - v(0.2, 0.2, 0.0)).norm() < 1e-12);
        // Crossed edges 2 mm apart.
        let over = [v(0.5, -0.5, 0.002), v(0.5, 0.5, 0.002), v(0.5, 0.0, 1.0)];
        let flat = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, -1.0, 0.0)];
        assert!((distance(&over, &flat).0 - 0.002).abs() < 1e-12);
        // One piercing the other.
        let pierce = [v(0.2, 0.2, -1.0), v(0.2, 0.2, 1.0), v(0.3, 0.3, 1.0)];
        assert_eq!(distance(&pierce, &t).0, 0.0);
        assert!(within(&pierce, &t, 0.0));
        // Coplanar, overlapping without crossing edges (one inside the other).
        let small = [v(0.1, 0.1, 0.0), v(0.2, 0.1, 0.0), v(0.1, 0.2, 0.0)];
        assert!(distance(&small, &t).0 < 1e-12);
    }

    #[test]
    fn within_agrees_with_distance_on_random_pairs() {
        let mut rng = crate::rng::Rng::new(7);
        let mut r = || rng.range(-1.0, 1.0) as f64;
        for _ in 0..20_000 {
            let s = [v(r(), r(), r()), v(r(), r(), r()), v(r(), r(), r())];
            let o = v(r(), r(), r()) * 1.5;
            let t = [
                v(r(), r(), r()) + o,
                v(r(), r(), r()) + o,
                v(r(), r(), r()) + o,
            ];
            let (d, a, b) = distance(&s, &t);
            assert!(((a - b).norm() - d).abs() < 1e-9);
            // No corner of one is closer to the other than the reported
            // distance (a lower bound the closest points must respect).
            for p in &s {
                assert!((closest_on_triangle(p, &t) - p).norm() >= d - 1e-9);
            }
            let m = 0.1;
            assert_eq!(within(&s, &t, m), d <= m, "{d}");
        }
    }

    #[test]
    fn the_lower_bound_never_exceeds_the_distance_and_is_it_for_parallel_faces() {
        let mut rng = crate::rng::Rng::new(11);
        let mut r = || rng.range(-1.0, 1.0) as f64;
        let mut positive = 0;
        for _ in 0..20_000 {
            let s = [v(r(), r(), r()), v(r(), r(), r()), v(r(), r(), r())];
            let o = v(r(), r(), r()) * 2.0;
            let t = [
                v(r(), r(), r()) + o,
                v(r(), r(), r()) + o,
                v(r(), r(), r()) + o,
            ];
            let (gap, d) = (lower_bound(&s, &t), distance(&s, &t).0);
            assert!(gap <= d + 1e-12, "lower bound {gap} above the distance {d}");
            assert!(plane_gap(&s, &t) <= gap);
            positive += (gap > 0.0) as u32;
        }
        assert!(positive > 5_000, "only {positive} pairs with a gap");
        // A face 0.5 mm above an overlapping parallel one, as a part lying
        // on a CAD face: the bound is the distance.
        let t = unit();
        let s = [v(0.1, 0.1, 5e-4), v(0.9, 0.05, 5e-4), v(0.2, 0.7, 5e-4)];
        assert!((lower_bound(&s, &t) - distance(&s, &t).0).abs() < 1e-15);
        // Two slivers side by side, 1 mm apart, as a peg's wall beside a
        // hole's: the planes pass them (each holds the other's corners on
        // both sides), the centroids' line does not.
        let a = [v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.04), v(0.002, 0.0005, 0.0)];
        let b = [
            v(0.0, 0.001, 0.0),
            v(0.0, 0.001, 0.04),
            v(0.002, 0.0015, 0.04),
        ];
        let d = distance(&a, &b).0;
        assert!(
            lower_bound(&a, &b) > 0.9 * d,
            "{} against {d}",
            lower_bound(&a, &b)
        );
    }

    #[test]
    fn degenerate_triangles_do_not_give_nan() {
        let line = [v(0.0, 0.0, 1.0), v(1.0, 0.0, 1.0), v(2.0, 0.0, 1.0)];
        let (d, _, _) = distance(&line, &unit());
        assert!((d - 1.0).abs() < 1e-12, "{d}");
        let point = [v(0.2, 0.2, 0.5); 3];
        assert!((distance(&point, &unit()).0 - 0.5).abs() < 1e-12);
    }
}
