//! A bounding-volume tree of oriented boxes over a mesh's triangles.
//!
//! CAD exports are full of slivers: the fan of a disk, the long thin
//! triangles of a face with a hole. An axis-aligned box around a sliver
//! that runs diagonally is mostly empty, so two meshes whose slivers face
//! each other overlap box against box almost everywhere. A box turned along
//! the triangles it holds (the principal axes of their corners, as
//! Gottschalk, Lin and Manocha's OBBTree, SIGGRAPH 1996, and FCL do) stays
//! thin, and two such boxes are told apart by 15 separating axes.
//!
//! One triangle per leaf; a node splits its triangles at the mean of their
//! centroids along its longest axis.

use crate::na::{Matrix3, Point3, SymmetricEigen, Vector3};
use crate::Real;

/// An oriented box: centre, axes (the columns of a rotation), half extents.
#[derive(Clone, Copy, Debug)]
pub struct Obb {
    pub center: Vector3<Real>,
    pub axes: Matrix3<Real>,
    pub half: Vector3<Real>,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    obb: Obb,
    /// A leaf's triangle, or an inner node's first child (the second
    /// follows it).
    child: u32,
    leaf: bool,
}

/// The tree and the triangles' corners, in the mesh's frame.
#[derive(Clone, Debug)]
pub struct ObbTree {
    nodes: Vec<Node>,
    triangles: Vec<[Point3<Real>; 3]>,
}

impl ObbTree {
    /// Builds the tree of `triangles` (indices into `vertices`).
    pub fn new(vertices: &[Point3<Real>], triangles: &[[u32; 3]]) -> ObbTree {
        let triangles: Vec<[Point3<Real>; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| vertices[i as usize]))
            .collect();
        let mut tree = ObbTree {
            nodes: Vec::with_capacity(2 * triangles.len()),
            triangles,
        };
        let mut order: Vec<u32> = (0..tree.triangles.len() as u32).collect();
        if !order.is_empty() {
            tree.nodes.push(tree.leaf_placeholder());
            tree.build(0, &mut order);
        }
        tree
    }

    fn leaf_placeholder(&self) -> Node {
        Node {
            obb: Obb {
                center: Vector3::zeros(),
                axes: Matrix3::identity(),
                half: Vector3::zeros(),
            },
            child: 0,
            leaf: true,
        }
    }

    fn build(&mut self, at: usize, items: &mut [u32]) {
        let obb = fit(items.iter().flat_map(|&t| self.triangles[t as usize]));
        if items.len() == 1 {
            self.nodes[at] = Node {
                obb,
                child: items[0],
                leaf: true,
            };
            return;
        }
        // Split along the longest axis at the mean centroid; fall back to
        // halves by count when every centroid is on one side.
        let axis = obb.half.imax();
        let dir = obb.axes.column(axis).into_owned();
        let key = |t: u32| {
            let [a, b, c] = self.triangles[t as usize];
            (a.coords + b.coords + c.coords).dot(&dir) / 3.0
        };
        let mean = items.iter().map(|&t| key(t)).sum::<Real>() / items.len() as Real;
        let mut left = 0;
        for i in 0..items.len() {
            if key(items[i]) < mean {
                items.swap(i, left);
                left += 1;
            }
        }
        if left == 0 || left == items.len() {
            items.sort_by(|&a, &b| key(a).total_cmp(&key(b)));
            left = items.len() / 2;
        }
        let child = self.nodes.len();
        self.nodes.push(self.leaf_placeholder());
        self.nodes.push(self.leaf_placeholder());
        self.nodes[at] = Node {
            obb,
            child: child as u32,
            leaf: false,
        };
        let (l, r) = items.split_at_mut(left);
        self.build(child, l);
        self.build(child + 1, r);
    }

    /// The corners of triangle `i`, in the mesh's frame.
    pub fn triangle(&self, i: u32) -> [Point3<Real>; 3] {
        self.triangles[i as usize]
    }

    /// The triangles whose boxes come within `radius` of `p` (the mesh's
    /// frame): the candidates for the faces that meet at a point of the
    /// surface.
    pub fn near_point(&self, p: &Point3<Real>, radius: Real) -> Vec<u32> {
        let mut out = Vec::new();
        if self.nodes.is_empty() {
            return out;
        }
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i as usize];
            let local = node.obb.axes.transpose() * (p.coords - node.obb.center);
            let outside = (local.abs() - node.obb.half).sup(&Vector3::zeros());
            if outside.norm() > radius {
                continue;
            }
            if node.leaf {
                out.push(node.child);
            } else {
                stack.extend([node.child, node.child + 1]);
            }
        }
        out
    }

    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Calls `leaf(i, j)` for each pair of triangles (of `self`, of `other`)
    /// whose boxes, `self`'s placed in `other`'s frame by `rotation` and
    /// `translation`, come within `margin()` ([`separation`]); stops when `leaf`
    /// returns true, and says whether it did. `margin` is read at each pair
    /// of nodes, so a search for the closest pair can shrink it.
    pub fn pairs(
        &self,
        rotation: &Matrix3<Real>,
        translation: &Vector3<Real>,
        other: &ObbTree,
        margin: &dyn Fn() -> Real,
        leaf: &mut dyn FnMut(u32, u32) -> bool,
    ) -> bool {
        if self.nodes.is_empty() || other.nodes.is_empty() {
            return false;
        }
        let mut stack: Vec<(u32, u32)> = Vec::with_capacity(64);
        stack.push((0, 0));
        while let Some((i, j)) = stack.pop() {
            let (a, b) = (&self.nodes[i as usize], &other.nodes[j as usize]);
            if !overlap(&a.obb, rotation, translation, &b.obb, margin()) {
                continue;
            }
            match self.open(other, i, j) {
                None => {
                    if leaf(a.child, b.child) {
                        return true;
                    }
                }
                Some(children) => stack.extend(children),
            }
        }
        false
    }

    /// The two pairs of nodes that nodes `i` (of `self`) and `j` (of
    /// `other`) open into: the larger box's children with the other, or the
    /// children of the one that is not a leaf; none for two leaves.
    fn open(&self, other: &ObbTree, i: u32, j: u32) -> Option<[(u32, u32); 2]> {
        let (a, b) = (&self.nodes[i as usize], &other.nodes[j as usize]);
        let mine = [(a.child, j), (a.child + 1, j)];
        let theirs = [(i, b.child), (i, b.child + 1)];
        match (a.leaf, b.leaf) {
            (true, true) => None,
            (false, true) => Some(mine),
            (true, false) => Some(theirs),
            (false, false) if a.obb.half.max() >= b.obb.half.max() => Some(mine),
            (false, false) => Some(theirs),
        }
    }

    /// As [`Self::pairs`], for a search of the closest pair: pairs of boxes
    /// farther apart than `bound()` are pruned, and of the two pairs a node
    /// opens into the nearer is visited first, so that the bound tightens
    /// early. A search that starts with a bound of centimetres (the drop of
    /// a contact sample onto a curved face) otherwise opens every pair of
    /// boxes within it before it finds a close one.
    pub fn nearest_pairs(
        &self,
        rotation: &Matrix3<Real>,
        translation: &Vector3<Real>,
        other: &ObbTree,
        bound: &dyn Fn() -> Real,
        leaf: &mut dyn FnMut(u32, u32) -> bool,
    ) -> bool {
        if self.nodes.is_empty() || other.nodes.is_empty() {
            return false;
        }
        let gap = |i: u32, j: u32| {
            let (a, b) = (&self.nodes[i as usize], &other.nodes[j as usize]);
            separation(&a.obb, rotation, translation, &b.obb, bound())
        };
        let mut stack: Vec<(u32, u32, Real)> = Vec::with_capacity(64);
        stack.push((0, 0, gap(0, 0)));
        while let Some((i, j, g)) = stack.pop() {
            if g > bound() {
                continue;
            }
            let Some([(i1, j1), (i2, j2)]) = self.open(other, i, j) else {
                let (a, b) = (&self.nodes[i as usize], &other.nodes[j as usize]);
                if leaf(a.child, b.child) {
                    return true;
                }
                continue;
            };
            let (g1, g2) = (gap(i1, j1), gap(i2, j2));
            // The nearer is pushed last, to be popped first.
            if g1 <= g2 {
                stack.extend([(i2, j2, g2), (i1, j1, g1)]);
            } else {
                stack.extend([(i1, j1, g1), (i2, j2, g2)]);
            }
        }
        false
    }
}

/// The box of `points` along their principal axes.
fn fit(points: impl Iterator<Item = Point3<Real>> + Clone) -> Obb {
    let (mut sum, mut n) = (Vector3::<f64>::zeros(), 0.0);
    for p in points.clone() {
        sum += p.coords.cast::<f64>();
        n += 1.0;
    }
    let mean = sum / n;
    let mut cov = Matrix3::<f64>::zeros();
    for p in points.clone() {
        let d = p.coords.cast::<f64>() - mean;
        cov += d * d.transpose();
    }
    let eigen = SymmetricEigen::new(cov / n);
    let mut axes = eigen.eigenvectors;
    // A right-handed frame (the sign of an eigenvector is arbitrary).
    let third = axes.column(0).cross(&axes.column(1));
    axes.set_column(2, &third);
    if !axes.iter().all(|c| c.is_finite()) || (axes.determinant() - 1.0).abs() > 1e-3 {
        axes = Matrix3::identity();
    }
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(-f64::INFINITY),
    );
    for p in points {
        let l = axes.transpose() * p.coords.cast::<f64>();
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    // Rounding of the corners (f32) must not leave a corner outside its box.
    let pad = 1e-6 * (hi - lo).max().max(1e-3);
    let half = ((hi - lo) / 2.0).add_scalar(pad);
    Obb {
        center: (axes * ((lo + hi) / 2.0)).cast::<Real>(),
        axes: axes.cast::<Real>(),
        half: half.cast::<Real>(),
    }
}

/// Whether box `a`, placed in `b`'s frame by (`rotation`, `translation`),
/// comes within `margin` of box `b`: [`separation`] is at most `margin`.
pub fn overlap(
    a: &Obb,
    rotation: &Matrix3<Real>,
    translation: &Vector3<Real>,
    b: &Obb,
    margin: Real,
) -> bool {
    separation(a, rotation, translation, b, margin) <= margin
}

/// A lower bound on the distance between box `a`, placed in `b`'s frame by
/// (`rotation`, `translation`), and box `b`: the widest gap between their
/// shadows on the 15 separating axes of Gottschalk et al. (0 or less when
/// they overlap), with a small allowance for rounding. Returns as soon as
/// one axis shows a gap wider than `stop`.
///
/// A box grown by a margin on every side, which this replaced, stands for
/// the points within the margin along its own axes only: diagonally it
/// reaches √3 times farther, and its shadow on the other box's axes and on
/// the cross axes is wider still. Near a CAD face at the validator's
/// margin that kept thousands of pairs of thin boxes open that are farther
/// apart than the margin.
pub fn separation(
    a: &Obb,
    rotation: &Matrix3<Real>,
    translation: &Vector3<Real>,
    b: &Obb,
    stop: Real,
) -> Real {
    const EPS: Real = 1e-6;
    // Below this length a cross axis is two nearly parallel edges: its
    // direction is rounding, and the face axes bound that case.
    const PARALLEL: Real = 1e-3;
    // a's axes and centre in b's box frame.
    let r = b.axes.transpose() * (rotation * a.axes);
    let t = b.axes.transpose() * (rotation * a.center + translation - b.center);
    let (ha, hb) = (a.half, b.half);
    let abs = r.map(|x| x.abs() + EPS);
    let mut widest = Real::NEG_INFINITY;
    for i in 0..3 {
        let ra = ha.x * abs[(i, 0)] + ha.y * abs[(i, 1)] + ha.z * abs[(i, 2)];
        widest = widest.max(t[i].abs() - ra - hb[i]);
        if widest > stop {
            return widest;
        }
    }
    for j in 0..3 {
        let rb = hb.x * abs[(0, j)] + hb.y * abs[(1, j)] + hb.z * abs[(2, j)];
        let tj = t.x * r[(0, j)] + t.y * r[(1, j)] + t.z * r[(2, j)];
        // a's axis j is a unit vector; its coordinates are rounded.
        widest = widest.max((tj.abs() - ha[j] - rb) * (1.0 - EPS));
        if widest > stop {
            return widest;
        }
    }
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            // The axis b_i × a_j, of length sin(angle between them).
            let length = (r[(i1, j)] * r[(i1, j)] + r[(i2, j)] * r[(i2, j)]).sqrt();
            if length < PARALLEL {
                continue;
            }
            let ra = ha[j1] * abs[(i, j2)] + ha[j2] * abs[(i, j1)];
            let rb = hb[i1] * abs[(i2, j)] + hb[i2] * abs[(i1, j)];
            let d = t[i2] * r[(i1, j)] - t[i1] * r[(i2, j)];
            widest = widest.max((d.abs() - ra - rb) / (length * (1.0 + EPS) + EPS));
            if widest > stop {
                return widest;
            }
        }
    }
    widest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::na::{Rotation3, UnitQuaternion};
    use crate::rng::Rng;

    fn corners(o: &Obb, rot: &Matrix3<Real>, tr: &Vector3<Real>) -> Vec<Vector3<Real>> {
        (0..8)
            .map(|k| {
                let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                let l = Vector3::new(s(1) * o.half.x, s(2) * o.half.y, s(4) * o.half.z);
                rot * (o.axes * l + o.center) + tr
            })
            .collect()
    }

    #[test]
    fn every_corner_is_inside_its_leaf_and_every_leaf_inside_its_parents() {
        let mut rng = Rng::new(2);
        let vertices: Vec<Point3<Real>> = (0..300)
            .map(|_| {
                Point3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-0.2, 0.2),
                    rng.range(-0.05, 0.05),
                )
            })
            .collect();
        let triangles: Vec<[u32; 3]> = (0..100).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let tree = ObbTree::new(&vertices, &triangles);
        assert_eq!(tree.nodes.len(), 2 * 100 - 1);
        let inside = |o: &Obb, p: &Vector3<Real>| {
            let l = o.axes.transpose() * (p - o.center);
            (0..3).all(|k| l[k].abs() <= o.half[k] + 1e-5)
        };
        // Walk down from the root, carrying the boxes above.
        let mut stack = vec![(0u32, Vec::<Obb>::new())];
        let mut leaves = 0;
        while let Some((i, mut above)) = stack.pop() {
            let n = tree.nodes[i as usize];
            above.push(n.obb);
            if n.leaf {
                leaves += 1;
                for p in tree.triangle(n.child) {
                    assert!(above.iter().all(|o| inside(o, &p.coords)));
                }
            } else {
                stack.push((n.child, above.clone()));
                stack.push((n.child + 1, above));
            }
        }
        assert_eq!(leaves, 100);
    }

    #[test]
    fn the_separation_is_a_lower_bound_on_the_boxes_distance() {
        // Against sampled points of both boxes: no pair of them is closer
        // than the separation, and the separation is not far below the
        // closest sampled pair for boxes well apart.
        let mut rng = Rng::new(21);
        let mut tight = 0;
        for _ in 0..400 {
            let mut obb = |spread: Real| Obb {
                center: Vector3::new(
                    rng.range(-spread, spread),
                    rng.range(-spread, spread),
                    rng.range(-spread, spread),
                ),
                axes: *Rotation3::from_scaled_axis(Vector3::new(
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                ))
                .matrix(),
                half: Vector3::new(
                    rng.range(0.01, 0.3),
                    rng.range(0.01, 0.3),
                    rng.range(0.0, 0.05),
                ),
            };
            let (a, b) = (obb(1.0), obb(0.2));
            let rot = *Rotation3::from_scaled_axis(Vector3::new(0.7, 0.1, -0.4)).matrix();
            let tr = Vector3::new(0.3, -0.1, 0.2);
            let gap = separation(&a, &rot, &tr, &b, Real::INFINITY);
            let mut point = |o: &Obb, rot: &Matrix3<Real>, tr: &Vector3<Real>| {
                let l = Vector3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                );
                rot * (o.axes * l.component_mul(&o.half) + o.center) + tr
            };
            let id = Matrix3::identity();
            let nearest = (0..3000)
                .map(|_| (point(&a, &rot, &tr) - point(&b, &id, &Vector3::zeros())).norm())
                .fold(Real::INFINITY, Real::min);
            assert!(
                gap <= nearest + 1e-5,
                "separation {gap} above a sampled distance {nearest}"
            );
            tight += (gap > 0.5 * nearest) as u32;
            // The early stop reports a gap beyond the stop, or the widest.
            let stopped = separation(&a, &rot, &tr, &b, 0.0);
            assert_eq!(stopped > 0.0, gap > 0.0);
        }
        assert!(tight > 100, "the bound is loose: {tight} of 400");
    }

    #[test]
    fn the_overlap_test_never_misses_and_usually_separates() {
        // Against sampling: points of one box inside the other mean overlap.
        let mut rng = Rng::new(9);
        let (mut separated, mut both) = (0, 0);
        for _ in 0..3000 {
            let mut obb = || Obb {
                center: Vector3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ),
                axes: *Rotation3::from_scaled_axis(Vector3::new(
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                ))
                .matrix(),
                half: Vector3::new(
                    rng.range(0.01, 0.8),
                    rng.range(0.01, 0.8),
                    rng.range(0.01, 0.3),
                ),
            };
            let (a, b) = (obb(), obb());
            let pose = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 1.0));
            let (rot, tr) = (
                *pose.to_rotation_matrix().matrix(),
                Vector3::new(0.1, 0.0, -0.2),
            );
            let hit = overlap(&a, &rot, &tr, &b, 0.0);
            // A point of a inside b proves overlap.
            let mut found = false;
            for _ in 0..400 {
                let l = Vector3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                );
                let p = rot * (a.axes * l.component_mul(&a.half) + a.center) + tr;
                let q = b.axes.transpose() * (p - b.center);
                if (0..3).all(|k| q[k].abs() <= b.half[k]) {
                    found = true;
                    break;
                }
            }
            assert!(
                !found || hit,
                "a sampled common point, but the test says apart"
            );
            // Separated boxes: all of a's corners beyond one face of b.
            let cs = corners(&a, &rot, &tr);
            let apart = (0..3).any(|k| {
                let h: Vec<Real> = cs
                    .iter()
                    .map(|c| (b.axes.transpose() * (c - b.center))[k])
                    .collect();
                h.iter().all(|&x| x > b.half[k]) || h.iter().all(|&x| x < -b.half[k])
            });
            assert!(
                !(apart && hit),
                "beyond a face of b, but the test says overlap"
            );
            separated += apart as u32;
            both += found as u32;
        }
        assert!(
            separated > 300 && both > 300,
            "{separated} apart, {both} overlapping"
        );
    }
}
