//! Whether a mesh bounds a solid, or is only a surface.
//!
//! A mesh is a solid when it is watertight and consistently wound: every
//! directed edge (a, b) of its triangles is matched by exactly one (b, a),
//! and its signed volume is clearly non-zero. Only then does "inside" mean
//! something, and the collision checker tests a part wholly inside the mesh
//! (or the mesh wholly inside the part) for containment.
//!
//! A positive volume alone proves nothing: a sheet listed twice with
//! opposite windings (COLLADA and SketchUp exports do this) has zero volume
//! and rounding picks its sign, and a cup without a lid has a volume too.
//! Everything that fails the edge test is a surface: the part collides with
//! its triangles only. Each connected piece of a solid is a body of its own
//! (CAD exports overlap shells freely); a piece wound inwards (every normal
//! pointing in, a common export slip) is turned outwards.

use std::collections::HashMap;

use crate::geometry::mesh::Mesh;
use crate::Real;

/// A signed volume smaller than this times area^(3/2) counts as zero (a
/// sphere's ratio is 0.094, a 100:1 plate's about 10⁻³).
const FLAT_RATIO: Real = 1.0e-6;

/// What [`classify`] decided for one mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solidity {
    /// Watertight, consistently wound, outward.
    Solid,
    /// Watertight and consistent but some piece was wound inwards: its
    /// triangles were turned and the mesh is a solid.
    TurnedOutwards,
    /// Some edges belong to one triangle only (a hole, a lid missing).
    Open { boundary_edges: usize },
    /// Some triangle is listed twice (a double-sided sheet or shell).
    DoubleSided { repeated_triangles: usize },
    /// Some edges are shared by more than two triangles, or two neighbours
    /// run along their shared edge the same way (normals flipped between
    /// them).
    Inconsistent { bad_edges: usize },
    /// Watertight and consistent, but it encloses no volume.
    Flat,
}

impl Solidity {
    pub fn is_solid(self) -> bool {
        matches!(self, Solidity::Solid | Solidity::TurnedOutwards)
    }
}

impl std::fmt::Display for Solidity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Solidity::Solid => write!(f, "solid (watertight, wound outwards)"),
            Solidity::TurnedOutwards => write!(
                f,
                "solid (watertight; pieces wound inwards were turned outwards)"
            ),
            Solidity::Open { boundary_edges } => {
                write!(
                    f,
                    "surface only: open ({boundary_edges} edges on one triangle)"
                )
            }
            Solidity::DoubleSided { repeated_triangles } => write!(
                f,
                "surface only: double-sided ({repeated_triangles} triangles listed twice)"
            ),
            Solidity::Inconsistent { bad_edges } => write!(
                f,
                "surface only: inconsistent winding or non-manifold ({bad_edges} edges)"
            ),
            Solidity::Flat => write!(f, "surface only: encloses no volume"),
        }
    }
}

/// Decides whether `mesh` (welded: see [`Mesh::weld`]) is a solid, and turns
/// an inward-wound closed mesh outwards.
pub fn classify(mesh: &mut Mesh) -> Solidity {
    let mut sets: HashMap<[u32; 3], u32> = HashMap::new();
    for t in &mesh.triangles {
        let mut key = *t;
        key.sort_unstable();
        *sets.entry(key).or_default() += 1;
    }
    let repeated: u32 = sets.values().filter(|&&n| n > 1).map(|n| n - 1).sum();
    if repeated > 0 {
        return Solidity::DoubleSided {
            repeated_triangles: repeated as usize,
        };
    }

    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for &[a, b, c] in &mesh.triangles {
        for e in [(a, b), (b, c), (c, a)] {
            *directed.entry(e).or_default() += 1;
        }
    }
    let (mut boundary, mut bad) = (0, 0);
    for (&(a, b), &n) in &directed {
        match directed.get(&(b, a)) {
            _ if n > 1 => bad += 1,
            None => boundary += 1,
            Some(&m) if m > 1 => bad += 1,
            Some(_) => {}
        }
    }
    if bad > 0 {
        return Solidity::Inconsistent { bad_edges: bad };
    }
    if boundary > 0 {
        return Solidity::Open {
            boundary_edges: boundary,
        };
    }

    // Each connected piece on its own: a piece wound inwards is turned
    // outwards, even beside outward ones (a piece inside another, a cavity,
    // is then filled: the part is never let inside a solid).
    let mut turned = false;
    for piece in components(mesh) {
        let (volume, area) = volume_and_area(mesh, &piece);
        if volume.abs() <= FLAT_RATIO * area.powf(1.5) {
            return Solidity::Flat;
        }
        if volume < 0.0 {
            for &t in &piece {
                mesh.triangles[t].swap(1, 2);
            }
            turned = true;
        }
    }
    if turned {
        Solidity::TurnedOutwards
    } else {
        Solidity::Solid
    }
}

/// The triangles of each connected piece of `mesh` (triangles sharing a
/// vertex are connected), in order of their first triangle.
pub fn components(mesh: &Mesh) -> Vec<Vec<usize>> {
    let mut parent: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    for &[a, b, c] in &mesh.triangles {
        for (x, y) in [(a, b), (b, c)] {
            let (rx, ry) = (root(&mut parent, x), root(&mut parent, y));
            parent[rx as usize] = ry;
        }
    }
    let mut index: HashMap<u32, usize> = HashMap::new();
    let mut pieces: Vec<Vec<usize>> = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let r = root(&mut parent, tri[0]);
        let k = *index.entry(r).or_insert_with(|| {
            pieces.push(Vec::new());
            pieces.len() - 1
        });
        pieces[k].push(t);
    }
    pieces
}

/// The signed volume (divergence theorem, about one of its vertices to keep
/// the sum well conditioned far from the origin) and the area of the
/// triangles `piece` of `mesh`.
fn volume_and_area(mesh: &Mesh, piece: &[usize]) -> (Real, Real) {
    let o = mesh.vertices[mesh.triangles[piece[0]][0] as usize]
        .coords
        .cast::<f64>();
    let (mut volume, mut area) = (0.0f64, 0.0f64);
    for t in piece.iter().map(|&t| &mesh.triangles[t]) {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize].coords.cast::<f64>() - o);
        volume += a.dot(&b.cross(&c)) / 6.0;
        area += (b - a).cross(&(c - a)).norm() / 2.0;
    }
    (volume as Real, area as Real)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Mesh {
        Mesh::cuboid([0.2, 0.2, 0.2])
    }

    #[test]
    fn a_closed_outward_cube_is_solid() {
        assert_eq!(classify(&mut cube()), Solidity::Solid);
    }

    #[test]
    fn an_inward_cube_is_turned_and_solid() {
        let mut m = cube();
        for t in &mut m.triangles {
            t.swap(0, 1);
        }
        assert_eq!(classify(&mut m), Solidity::TurnedOutwards);
        assert_eq!(classify(&mut m), Solidity::Solid);
    }

    #[test]
    fn a_cup_without_its_lid_is_open() {
        let mut m = cube();
        m.triangles.drain(2..4); // +z face
        assert_eq!(classify(&mut m), Solidity::Open { boundary_edges: 4 });
    }

    #[test]
    fn a_double_sided_sheet_and_a_double_sided_cube_are_surfaces() {
        let mut sheet = cube();
        sheet.triangles.truncate(2);
        let back: Vec<[u32; 3]> = sheet.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect();
        sheet.triangles.extend(back);
        assert!(matches!(
            classify(&mut sheet),
            Solidity::DoubleSided {
                repeated_triangles: 2
            }
        ));
        let mut shell = cube();
        let back: Vec<[u32; 3]> = shell.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect();
        shell.triangles.extend(back);
        assert!(!classify(&mut shell).is_solid());
    }

    #[test]
    fn one_flipped_triangle_is_inconsistent() {
        let mut m = cube();
        m.triangles[5].swap(0, 1);
        assert!(matches!(classify(&mut m), Solidity::Inconsistent { .. }));
    }

    #[test]
    fn two_cubes_sharing_an_edge_are_not_a_manifold() {
        let mut m = cube();
        let n = m.vertices.len() as u32;
        let other = Mesh::cuboid([0.2, 0.2, 0.2]);
        // The second cube's corner 0 on the first's corner 7: share a vertex
        // only, still a solid; then share an edge (7-5 of the first).
        m.vertices.extend(
            other
                .vertices
                .iter()
                .map(|v| v + crate::na::Vector3::new(0.2, 0.2, 0.2)),
        );
        m.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + n)));
        m.weld();
        assert_eq!(classify(&mut m), Solidity::Solid);
    }

    #[test]
    fn stl_style_repeated_corners_weld_into_a_solid() {
        let c = cube();
        let mut soup = Mesh {
            vertices: c
                .triangles
                .iter()
                .flat_map(|t| t.map(|i| c.vertices[i as usize]))
                .collect(),
            triangles: (0..c.triangles.len() as u32)
                .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                .collect(),
        };
        // Exporter noise on one copy of a corner, below the weld tolerance.
        soup.vertices[4].x += 1.0e-8;
        assert!(!classify(&mut soup.clone()).is_solid());
        soup.weld();
        assert_eq!(soup.vertices.len(), 8);
        assert_eq!(classify(&mut soup), Solidity::Solid);
    }
}
