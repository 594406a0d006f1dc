//! Triangle meshes read from OBJ and STL files (units: metres, after scale).
//!
//! Only geometry is read: OBJ `v` and `f` records (polygons are split into a
//! fan of triangles, negative indices count from the end), binary and ASCII
//! STL. Everything else in the files is ignored. A mesh that would make the
//! collision checker misbehave is refused here with a clear error.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::na::Point3;
use crate::Real;

/// Vertices closer than this fraction of a mesh's size are one vertex
/// (10⁻⁶ of a 0.2 m part is 0.2 µm: above the rounding of six-digit text
/// exports, far below any feature a part is made with).
pub const WELD_TOLERANCE: Real = 1.0e-6;

/// The most triangles one mesh may have: two million build their trees in
/// about a second and half a gigabyte; ten million took 4 GB.
pub const MAX_TRIANGLES: usize = 2_000_000;

/// Vertices and triangles, indices into `vertices`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<Point3<Real>>,
    pub triangles: Vec<[u32; 3]>,
}

#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("cannot read mesh {path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("mesh {path}: unknown file type (expected .obj or .stl)")]
    UnknownFormat { path: PathBuf },
    #[error("mesh {path}, line {line}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("mesh {path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

impl MeshError {
    /// The same error with its file named relative to `root`
    /// ([`crate::scene::SceneError::relative_to`]).
    pub fn relative_to(self, root: &Path) -> MeshError {
        let r = |p: PathBuf| crate::files::relative(p, root);
        match self {
            MeshError::Io { path, cause } => MeshError::Io {
                path: r(path),
                cause,
            },
            MeshError::UnknownFormat { path } => MeshError::UnknownFormat { path: r(path) },
            MeshError::Syntax {
                path,
                line,
                message,
            } => MeshError::Syntax {
                path: r(path),
                line,
                message,
            },
            MeshError::Invalid { path, message } => MeshError::Invalid {
                path: r(path),
                message,
            },
        }
    }
}

impl Mesh {
    /// Reads an OBJ or STL file (chosen by extension) and multiplies every
    /// coordinate by `scale`.
    pub fn load(path: &Path, scale: Real) -> Result<Mesh, MeshError> {
        let bytes =
            crate::files::read_regular(path, crate::files::MAX_MESH_BYTES).map_err(|cause| {
                MeshError::Io {
                    path: path.to_owned(),
                    cause,
                }
            })?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let mut mesh = match ext.as_deref() {
            Some("obj") => parse_obj(&String::from_utf8_lossy(&bytes), path)?,
            Some("stl") => parse_stl(&bytes, path)?,
            _ => {
                return Err(MeshError::UnknownFormat {
                    path: path.to_owned(),
                })
            }
        };
        for v in &mut mesh.vertices {
            *v *= scale;
        }
        mesh.validate(path)?;
        mesh.weld();
        if mesh.triangles.is_empty() {
            return Err(MeshError::Invalid {
                path: path.to_owned(),
                message: "every triangle has two corners at the same point".into(),
            });
        }
        Ok(mesh)
    }

    /// An axis-aligned box centred on the origin with the given edge lengths.
    pub fn cuboid(size: [Real; 3]) -> Mesh {
        let h = [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0];
        let vertices = (0..8)
            .map(|i| {
                let s = |bit: usize, k: usize| if i & bit != 0 { h[k] } else { -h[k] };
                Point3::new(s(1, 0), s(2, 1), s(4, 2))
            })
            .collect();
        // Outward-facing triangles, two per face.
        let triangles = vec![
            [0, 2, 3],
            [0, 3, 1],
            [4, 5, 7],
            [4, 7, 6], // -z, +z
            [0, 1, 5],
            [0, 5, 4],
            [2, 6, 7],
            [2, 7, 3], // -y, +y
            [0, 4, 6],
            [0, 6, 2],
            [1, 3, 7],
            [1, 7, 5], // -x, +x
        ];
        Mesh {
            vertices,
            triangles,
        }
    }

    /// Checks what parry3d and the planner rely on: some triangles, finite
    /// coordinates, indices in range, and a non-zero size.
    pub fn validate(&self, path: &Path) -> Result<(), MeshError> {
        let invalid = |message: String| MeshError::Invalid {
            path: path.to_owned(),
            message,
        };
        if self.triangles.is_empty() {
            return Err(invalid("the mesh has no triangles".into()));
        }
        if let Some(i) = self
            .vertices
            .iter()
            .position(|v| !v.coords.iter().all(|c| c.is_finite() && c.abs() <= 1.0e4))
        {
            return Err(invalid(format!(
                "vertex {} has a NaN, infinite or larger than 10 km coordinate (after scale)",
                i + 1
            )));
        }
        let n = self.vertices.len() as u32;
        if let Some((t, tri)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, tri)| tri.iter().any(|&i| i >= n))
        {
            return Err(invalid(format!(
                "triangle {} uses vertex index {} but the mesh has {} vertices",
                t + 1,
                tri.iter().max().unwrap_or(&0) + 1,
                n
            )));
        }
        if self.radius_about_origin() == 0.0 {
            return Err(invalid("all vertices are at the origin".into()));
        }
        if self.extent() == 0.0 {
            return Err(invalid("all vertices are at one point".into()));
        }
        Ok(())
    }

    /// Merges vertices closer than [`WELD_TOLERANCE`] times the mesh's size
    /// into one and drops the triangles that then repeat a vertex.
    ///
    /// STL lists every corner once per triangle that meets there, and many
    /// exporters write the same corner with a last digit of difference; the
    /// solidity test ([`crate::geometry::solidity`]) needs triangles that share an
    /// edge to share its vertex indices, and the contact point needs each
    /// corner once.
    pub fn weld(&mut self) {
        let size = self.extent();
        if size == 0.0 {
            return;
        }
        let tol = WELD_TOLERANCE * size;
        let cell = |p: &Point3<Real>| p.coords.map(|c| (c / tol).floor() as i64);
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut kept: Vec<Point3<Real>> = Vec::with_capacity(self.vertices.len());
        let mut remap = Vec::with_capacity(self.vertices.len());
        for p in &self.vertices {
            let c = cell(p);
            let mut found = None;
            'search: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let key = [c.x + dx, c.y + dy, c.z + dz];
                        for &k in grid.get(&key).into_iter().flatten() {
                            if (kept[k as usize] - p).norm() <= tol {
                                found = Some(k);
                                break 'search;
                            }
                        }
                    }
                }
            }
            let index = found.unwrap_or_else(|| {
                kept.push(*p);
                let k = kept.len() as u32 - 1;
                grid.entry([c.x, c.y, c.z]).or_default().push(k);
                k
            });
            remap.push(index);
        }
        self.vertices = kept;
        self.triangles = self
            .triangles
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .filter(|[a, b, c]| a != b && b != c && a != c)
            .collect();
    }

    /// The longest edge of the mesh's bounding box (metres).
    pub fn extent(&self) -> Real {
        let Some(first) = self.vertices.first() else {
            return 0.0;
        };
        let (mut lo, mut hi) = (first.coords, first.coords);
        for v in &self.vertices {
            lo = lo.inf(&v.coords);
            hi = hi.sup(&v.coords);
        }
        (hi - lo).max()
    }

    /// The largest distance from the origin of the mesh frame to a vertex.
    pub fn radius_about_origin(&self) -> Real {
        self.vertices
            .iter()
            .map(|v| v.coords.norm())
            .fold(0.0, Real::max)
    }
}

fn parse_obj(text: &str, path: &Path) -> Result<Mesh, MeshError> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let syntax = |message: String| MeshError::Syntax {
            path: path.to_owned(),
            line: n + 1,
            message,
        };
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let mut c = [0.0 as Real; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let w = words
                        .next()
                        .ok_or_else(|| syntax(format!("vertex has {k} coordinates, expected 3")))?;
                    *slot = w
                        .parse()
                        .map_err(|_| syntax(format!("'{w}' is not a number")))?;
                }
                vertices.push(Point3::new(c[0], c[1], c[2]));
                // Three corners a triangle at most are ever needed.
                too_many(vertices.len() / 3, path)?;
            }
            Some("f") => {
                let mut face = Vec::with_capacity(4);
                for w in words {
                    let first = w.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|_| syntax(format!("'{w}' is not a vertex index")))?;
                    let count = vertices.len() as i64;
                    let index = match i {
                        0 => return Err(syntax("vertex index 0 (OBJ counts from 1)".into())),
                        i if i > 0 => i - 1,
                        i => count + i,
                    };
                    if index < 0 || index >= count {
                        return Err(syntax(format!(
                            "vertex index {i} is out of range ({count} vertices so far)"
                        )));
                    }
                    face.push(index as u32);
                }
                if face.len() < 3 {
                    return Err(syntax(format!("face has {} vertices, needs 3", face.len())));
                }
                for k in 1..face.len() - 1 {
                    triangles.push([face[0], face[k], face[k + 1]]);
                }
                too_many(triangles.len(), path)?;
            }
            _ => {}
        }
    }
    Ok(Mesh {
        vertices,
        triangles,
    })
}

fn parse_stl(bytes: &[u8], path: &Path) -> Result<Mesh, MeshError> {
    // A binary STL may also start with "solid": trust the size field first.
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            too_many(count, path)?;
            return Ok(parse_stl_binary(&bytes[84..], count));
        }
    }
    let text = String::from_utf8_lossy(bytes);
    if text.trim_start().starts_with("solid") {
        return parse_stl_ascii(&text, path);
    }
    Err(MeshError::Invalid {
        path: path.to_owned(),
        message: "neither ASCII STL (starting with 'solid') nor binary STL (84-byte header, \
                  50 bytes per triangle)"
            .into(),
    })
}

fn too_many(triangles: usize, path: &Path) -> Result<(), MeshError> {
    if triangles > MAX_TRIANGLES {
        return Err(MeshError::Invalid {
            path: path.to_owned(),
            message: format!(
                "{triangles} triangles or more, above the {MAX_TRIANGLES} a mesh may have"
            ),
        });
    }
    Ok(())
}

fn parse_stl_binary(body: &[u8], count: usize) -> Mesh {
    let mut vertices = Vec::with_capacity(3 * count);
    for record in body.chunks_exact(50) {
        // 12 bytes of normal, then three vertices of three little-endian f32.
        for v in 0..3 {
            let at = |k: usize| {
                let o = 12 + 12 * v + 4 * k;
                f32::from_le_bytes([record[o], record[o + 1], record[o + 2], record[o + 3]]) as Real
            };
            vertices.push(Point3::new(at(0), at(1), at(2)));
        }
    }
    let triangles = (0..count as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Mesh {
        vertices,
        triangles,
    }
}

fn parse_stl_ascii(text: &str, path: &Path) -> Result<Mesh, MeshError> {
    let mut vertices = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let mut words = raw.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        let mut c = [0.0 as Real; 3];
        for slot in &mut c {
            let w = words.next().unwrap_or("");
            *slot = w.parse().map_err(|_| MeshError::Syntax {
                path: path.to_owned(),
                line: n + 1,
                message: format!("'{w}' is not a number"),
            })?;
        }
        vertices.push(Point3::new(c[0], c[1], c[2]));
        too_many(vertices.len() / 3, path)?;
    }
    if vertices.len() % 3 != 0 {
        return Err(MeshError::Invalid {
            path: path.to_owned(),
            message: format!("{} vertices do not make whole triangles", vertices.len()),
        });
    }
    let triangles = (0..vertices.len() as u32 / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Ok(Mesh {
        vertices,
        triangles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, bytes: &[u8]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("hrrtc-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn obj_quads_negative_indices_and_slashes() {
        let p = write(
            "quad.obj",
            b"# a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1/1/1 2//1 -2 -1\n",
        );
        let m = Mesh::load(&p, 2.0).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.vertices[2], Point3::new(2.0, 2.0, 0.0));
    }

    #[test]
    fn stl_binary_and_ascii_agree() {
        let tri = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1u32.to_le_bytes());
        bin.extend_from_slice(&[0u8; 12]);
        for v in &tri {
            for c in v {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0u8; 2]);
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                     vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let a = Mesh::load(&write("b.stl", &bin), 1.0).unwrap();
        let b = Mesh::load(&write("a.stl", ascii.as_bytes()), 1.0).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.triangles.len(), 1);
    }

    #[test]
    fn bad_meshes_are_refused_with_the_reason() {
        let cases: [(&str, &[u8], &str); 5] = [
            ("empty.obj", b"v 0 0 0\n", "no triangles"),
            ("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "NaN"),
            ("range.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", "out of range"),
            ("word.obj", b"v 0 zero 0\n", "line 1"),
            ("junk.stl", b"\x01\x02 not an stl", "neither ASCII"),
        ];
        for (name, bytes, expect) in cases {
            let err = Mesh::load(&write(name, bytes), 1.0)
                .unwrap_err()
                .to_string();
            assert!(err.contains(expect), "{name}: {err}");
        }
        let missing = Mesh::load(Path::new("/nonexistent/part.obj"), 1.0).unwrap_err();
        assert!(matches!(missing, MeshError::Io { .. }));
    }

    #[test]
    fn cuboid_is_closed_and_outward() {
        let m = Mesh::cuboid([2.0, 4.0, 6.0]);
        // Signed volume by the divergence theorem equals the box volume only
        // when every triangle faces outward.
        let vol: Real = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum();
        assert!((vol - 48.0).abs() < 1e-3, "{vol}");
    }
}
