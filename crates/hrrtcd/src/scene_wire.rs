//! The loaded scene as `get_scene` and `get_mesh` send it (PROTOCOL.md
//! section 10): boxes as their edge lengths, meshes as numbered chunks of
//! triangles, obstacles in pages that fit one reply.
//!
//! Meshes are numbered in the scene's order: the part first when it is a
//! mesh, then each mesh obstacle.

use hrrtc_core::geometry::collision::Solid;
use hrrtc_core::na::Point3;
use hrrtc_core::planner::PlannerSettings;
use hrrtc_core::scene::Scene;
use hrrtc_core::Real;
use hrrtc_link::convert::{pose_from_config, wide};
use hrrtc_proto::{
    Bounds, MeshChunk, SceneInfo, SceneObstacle, Shape, MAX_FRAME_BYTES, MESH_CHUNK_TRIANGLES,
};

/// Room left in a reply for its envelope (`v`, `id`, `ok`, `cmd`, ...).
const REPLY_ROOM: usize = 256;
/// Names and the description are clipped to this many characters on the
/// wire (the protocol allows 1024 bytes).
const MAX_TEXT_CHARS: usize = 200;

/// One triangle mesh of the scene, in its shape's frame.
struct MeshRef<'a> {
    vertices: &'a [Point3<Real>],
    triangles: &'a [[u32; 3]],
}

fn mesh_of(solid: &Solid) -> Option<MeshRef<'_>> {
    if solid.is_box {
        return None;
    }
    solid.shape.as_trimesh().map(|t| MeshRef {
        vertices: t.vertices(),
        triangles: t.indices(),
    })
}

/// Every mesh of the scene, in their numbering.
fn meshes(scene: &Scene) -> Vec<MeshRef<'_>> {
    let part = mesh_of(&scene.world.part).map(|_| MeshRef {
        vertices: &scene.part_mesh.vertices,
        triangles: &scene.part_mesh.triangles,
    });
    part.into_iter()
        .chain(
            scene
                .world
                .obstacles
                .iter()
                .filter_map(|o| mesh_of(&o.solid)),
        )
        .collect()
}

fn shape(solid: &Solid, number: &mut u64, triangles: usize) -> Shape {
    if let Some(c) = solid.shape.as_cuboid().filter(|_| solid.is_box) {
        let h = c.half_extents;
        return Shape::Box {
            size: [wide(2.0 * h.x), wide(2.0 * h.y), wide(2.0 * h.z)],
        };
    }
    let mesh = *number;
    *number += 1;
    Shape::Mesh {
        mesh,
        triangles: triangles as u64,
        chunks: triangles.div_ceil(MESH_CHUNK_TRIANGLES) as u64,
    }
}

fn clip(s: &str) -> String {
    s.chars().take(MAX_TEXT_CHARS).collect()
}

/// A name on the wire: clipped, and never empty (the protocol's names are
/// not; a scene file may leave one empty).
fn name(s: &str, otherwise: impl FnOnce() -> String) -> String {
    match clip(s.trim()) {
        n if n.is_empty() => otherwise(),
        n => n,
    }
}

/// The scene's facts and its obstacles from `first` on, as many as fit in
/// one reply (at least one, while any is left), in roadmap `generation`.
pub fn scene_info(scene: &Scene, first: u64, generation: u64) -> SceneInfo {
    let mut number = 0;
    let part_triangles = scene.part_mesh.triangles.len();
    let (min, max) = (scene.space.min, scene.space.max);
    let mut info = SceneInfo {
        name: name(&scene.name, || "scene".into()),
        description: clip(&scene.description),
        bounds: Bounds {
            min: [wide(min.x), wide(min.y), wide(min.z)],
            max: [wide(max.x), wide(max.y), wide(max.z)],
        },
        resolution: wide(PlannerSettings::for_scene(scene).resolution),
        start: pose_from_config(&scene.start),
        goal: pose_from_config(&scene.goal),
        part: shape(&scene.world.part, &mut number, part_triangles),
        obstacles_total: scene.world.obstacles.len() as u64,
        first,
        obstacles: Vec::new(),
        generation,
    };
    let mut used = rmp_serde::to_vec_named(&info).map_or(MAX_FRAME_BYTES, |b| b.len());
    for (i, o) in scene.world.obstacles.iter().enumerate() {
        let triangles = mesh_of(&o.solid).map_or(0, |m| m.triangles.len());
        // Numbering runs over every obstacle, so a page's mesh numbers are
        // the same whichever page asks.
        let shape = shape(&o.solid, &mut number, triangles);
        if (i as u64) < first {
            continue;
        }
        let obstacle = SceneObstacle {
            name: name(&o.name, || format!("obstacle {}", i + 1)),
            pose: pose_from_config(&o.pose),
            shape,
        };
        let size = rmp_serde::to_vec_named(&obstacle).map_or(MAX_FRAME_BYTES, |b| b.len());
        if !info.obstacles.is_empty() && used + size + REPLY_ROOM > MAX_FRAME_BYTES {
            break;
        }
        used += size;
        info.obstacles.push(obstacle);
    }
    info
}

/// Why `get_mesh` names no chunk of the scene.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
pub enum MeshChunkError {
    #[error("no mesh {mesh}: the scene has {meshes} meshes")]
    NoMesh { mesh: u64, meshes: usize },
    #[error("mesh {mesh} has {chunks} chunks, no chunk {chunk}")]
    NoChunk { mesh: u64, chunks: u64, chunk: u64 },
}

/// Chunk `chunk` of mesh `mesh`: its triangles re-indexed over the vertices
/// they use, or why there is no such chunk.
pub fn mesh_chunk(scene: &Scene, mesh: u64, chunk: u64) -> Result<MeshChunk, MeshChunkError> {
    let all = meshes(scene);
    let m = usize::try_from(mesh)
        .ok()
        .and_then(|i| all.get(i))
        .ok_or(MeshChunkError::NoMesh {
            mesh,
            meshes: all.len(),
        })?;
    let chunks = m.triangles.len().div_ceil(MESH_CHUNK_TRIANGLES) as u64;
    if chunk >= chunks {
        return Err(MeshChunkError::NoChunk {
            mesh,
            chunks,
            chunk,
        });
    }
    let start = chunk as usize * MESH_CHUNK_TRIANGLES;
    let end = (start + MESH_CHUNK_TRIANGLES).min(m.triangles.len());
    let mut local = std::collections::HashMap::new();
    let mut positions = Vec::new();
    let mut indices = Vec::with_capacity(3 * (end - start));
    for t in &m.triangles[start..end] {
        for &v in t {
            let next = local.len() as u32;
            let i = *local.entry(v).or_insert_with(|| {
                let p = m.vertices[v as usize];
                positions.extend([p.x as f32, p.y as f32, p.z as f32]);
                next
            });
            indices.push(i);
        }
    }
    Ok(MeshChunk {
        mesh,
        chunk,
        chunks,
        positions,
        indices,
    })
}
