//! The point shell of the moving part: points sampled on its surface, each
//! with the surface's outward normal, in the part frame.
//!
//! This is the "pointshell" half of McNeely, Puterbaugh and Troy's
//! voxmap-pointshell haptic rendering (SIGGRAPH 1999): the static scene is a
//! [`DistanceField`](crate::field::distance_field::DistanceField) and the moving part
//! is a cloud of surface points, so a contact query costs one field lookup
//! per point whatever the meshes' complexity.
//!
//! Sampling: every triangle is cut into a regular grid whose step is at most
//! `spacing` along its two shorter edges, and points closer than `spacing / 4`
//! to one already taken are merged (shared edges and vertices), their normals
//! averaged (so an edge point's normal bisects the two faces). A geometric
//! feature thinner than `spacing` can slip between two shell points: choose
//! `spacing` no larger than half the thinnest obstacle plate.

use std::collections::HashMap;

use hrrtc_core::geometry::mesh::Mesh;
use hrrtc_core::na::{Point3, Unit, Vector3};
use hrrtc_core::Real;

/// The shell point spacing used by [`PointShell::for_part`] (metres).
pub const DEFAULT_SPACING: Real = 0.005;
/// The most points [`PointShell::for_part`] makes: a larger part gets a
/// coarser spacing so that a contact query stays within the servo budget.
pub const MAX_POINTS: usize = 4096;

/// Surface points of the part with their outward unit normals (part frame).
#[derive(Clone, Debug)]
pub struct PointShell {
    pub points: Vec<Point3<Real>>,
    pub normals: Vec<Unit<Vector3<Real>>>,
    /// The sampling step actually used (metres).
    pub spacing: Real,
}

impl PointShell {
    /// Samples `mesh` at `spacing` (see the module documentation).
    pub fn sample(mesh: &Mesh, spacing: Real) -> PointShell {
        let spacing = spacing.max(1.0e-5);
        // Outward normals need outward triangles: a negative signed volume
        // means the mesh is wound inside out, so every normal is flipped.
        let flip = signed_volume(mesh) < 0.0;
        let merge = spacing / 4.0;
        let mut index: HashMap<[i64; 3], usize> = HashMap::new();
        let mut points: Vec<Point3<Real>> = Vec::new();
        let mut sums: Vec<Vector3<Real>> = Vec::new();
        for tri in &mesh.triangles {
            let [p0, p1, p2] = tri.map(|i| mesh.vertices[i as usize]);
            let mut n = (p1 - p0).cross(&(p2 - p0));
            if n.norm() <= Real::EPSILON {
                continue; // degenerate: no normal to give its points
            }
            n = n.normalize();
            if flip {
                n = -n;
            }
            // Grid along the two edges that meet opposite the longest one: for
            // the right triangles of a box face both halves then share one
            // lattice, and their points merge.
            let edges = [(p1 - p2).norm(), (p2 - p0).norm(), (p0 - p1).norm()];
            let apex = (0..3)
                .max_by(|&i, &j| edges[i].total_cmp(&edges[j]))
                .unwrap_or(0);
            let [a, b, c] = [[p0, p1, p2], [p1, p2, p0], [p2, p0, p1]][apex];
            let nb = ((b - a).norm() / spacing).ceil().max(1.0) as usize;
            let nc = ((c - a).norm() / spacing).ceil().max(1.0) as usize;
            for i in 0..=nb {
                for j in 0..=nc {
                    let (u, v) = (i as Real / nb as Real, j as Real / nc as Real);
                    if u + v > 1.0 + 1.0e-5 {
                        break;
                    }
                    let p = a + (b - a) * u + (c - a) * v;
                    let key = [0, 1, 2].map(|k| (p[k] / merge).round() as i64);
                    match index.get(&key) {
                        Some(&at) => sums[at] += n,
                        None => {
                            index.insert(key, points.len());
                            points.push(p);
                            sums.push(n);
                        }
                    }
                }
            }
        }
        let normals = sums
            .into_iter()
            .map(|s| Unit::try_new(s, 1.0e-6).unwrap_or(Vector3::z_axis()))
            .collect();
        PointShell {
            points,
            normals,
            spacing,
        }
    }

    /// A shell at [`DEFAULT_SPACING`], coarsened by √2 steps until it has at
    /// most [`MAX_POINTS`] points.
    pub fn for_part(mesh: &Mesh) -> PointShell {
        let mut spacing = DEFAULT_SPACING;
        loop {
            let shell = PointShell::sample(mesh, spacing);
            if shell.points.len() <= MAX_POINTS {
                return shell;
            }
            spacing *= std::f32::consts::SQRT_2 as Real;
        }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The largest distance from the part frame's origin to a shell point.
    pub fn radius(&self) -> Real {
        self.points
            .iter()
            .map(|p| p.coords.norm())
            .fold(0.0, Real::max)
    }
}

fn signed_volume(mesh: &Mesh) -> Real {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].coords);
            a.dot(&b.cross(&c))
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_shell_covers_every_face_with_outward_normals() {
        let shell = PointShell::sample(&Mesh::cuboid([0.1, 0.1, 0.1]), 0.01);
        // 11 × 11 grid points per face, shared edges merged: 6·81 + 12·9 + 8.
        assert_eq!(shell.len(), 6 * 81 + 12 * 9 + 8);
        for (p, n) in shell.points.iter().zip(&shell.normals) {
            // Every point is on the surface and its normal points away from
            // the centre.
            assert!((p.coords.abs().max() - 0.05).abs() < 1e-5);
            assert!(p.coords.dot(n) > 0.0);
        }
    }

    #[test]
    fn inside_out_meshes_still_get_outward_normals() {
        let mut m = Mesh::cuboid([0.1, 0.2, 0.3]);
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        let shell = PointShell::sample(&m, 0.02);
        assert!(shell
            .points
            .iter()
            .zip(&shell.normals)
            .all(|(p, n)| p.coords.dot(n) > 0.0));
    }

    #[test]
    fn large_parts_are_capped() {
        let shell = PointShell::for_part(&Mesh::cuboid([1.0, 1.0, 1.0]));
        assert!(shell.len() <= MAX_POINTS && shell.len() > MAX_POINTS / 3);
        assert!(shell.spacing > DEFAULT_SPACING);
    }
}
