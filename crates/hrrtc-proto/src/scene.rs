//! The scene on the wire: what `get_scene` and `get_mesh` return, so that a
//! front end (a browser, Unity, a Python viewer) draws the daemon's scene
//! without reading its TOML or mesh files.
//!
//! A scene may hold thousands of obstacles and meshes of any size, and every
//! reply must fit the protocol's 64 KiB frame, so both come in pages:
//! `get_scene` lists obstacles from `first` on, as many as fit, and each
//! mesh is sent as self-contained chunks of at most [`MESH_CHUNK_TRIANGLES`]
//! triangles, each with its own vertex and index arrays.

use serde::{Deserialize, Serialize};

use crate::geometry::{Pose, Vec3};
use crate::validate::{self as check, invalid, Invalid, Problem};

/// The most triangles in one mesh chunk: 1024 triangles use at most 3072
/// vertices, about 55 KiB in MessagePack with `f32` coordinates.
pub const MESH_CHUNK_TRIANGLES: usize = 1024;

/// The result of `get_scene`: the scene's fixed facts and one page of its
/// obstacles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SceneInfo {
    pub name: String,
    pub description: String,
    /// The box the part's origin stays in (m, scene frame).
    pub bounds: Bounds,
    /// δ, the planner's edge-validation step (m).
    pub resolution: f64,
    pub start: Pose,
    pub goal: Pose,
    /// The moving part, in its own frame: its pose is a configuration.
    pub part: Shape,
    /// How many obstacles the scene has in all.
    pub obstacles_total: u64,
    /// The number of `obstacles[0]` in the scene's order.
    pub first: u64,
    /// Obstacles `first`, `first + 1`, ...: as many as fit one reply. Ask
    /// again with `first` = `first + len(obstacles)` until `obstacles_total`.
    pub obstacles: Vec<SceneObstacle>,
    /// The roadmap generation ([`crate::Status::generation`]) when the page
    /// was made: pages of one scene all carry the same, so a client paging
    /// obstacles sees a `load_scene` in between. Absent from older daemons'
    /// replies (then 0).
    #[serde(default)]
    pub generation: u64,
}

/// An axis-aligned box in the scene frame (m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

/// A static obstacle: its shape, placed at `pose`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SceneObstacle {
    pub name: String,
    /// The shape's frame in the scene frame.
    pub pose: Pose,
    pub shape: Shape,
}

/// A box centred on its frame's origin, or a triangle mesh fetched with
/// `get_mesh`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Shape {
    /// `size`: the edge lengths along the frame's x, y and z (m).
    Box { size: Vec3 },
    /// `mesh`: the number to ask `get_mesh` for; `chunks` of it, holding
    /// `triangles` triangles in all.
    Mesh {
        mesh: u64,
        triangles: u64,
        chunks: u64,
    },
}

/// The result of `get_mesh`: triangles of one mesh, in the frame of the
/// shape that names it. A chunk stands alone: `indices` number its own
/// `positions`, so a front end may draw each chunk as one mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MeshChunk {
    pub mesh: u64,
    pub chunk: u64,
    pub chunks: u64,
    /// Vertex positions, flat: `[x0, y0, z0, x1, ...]` (m, MessagePack
    /// float 32).
    pub positions: Vec<f32>,
    /// Triangles, flat: three vertex numbers each, counter-clockwise seen
    /// from outside for a closed mesh.
    pub indices: Vec<u32>,
}

pub(crate) fn validate_scene(s: &SceneInfo) -> Result<(), Invalid> {
    check::text("name", &s.name, false)?;
    check::text("description", &s.description, true)?;
    for k in 0..3 {
        check::finite("bounds.min", s.bounds.min[k])?;
        check::finite("bounds.max", s.bounds.max[k])?;
        if s.bounds.min[k] >= s.bounds.max[k] {
            return Err(invalid(
                "bounds",
                Problem::Inconsistent("min < max on every axis"),
            ));
        }
    }
    check::non_negative("resolution", s.resolution)?;
    check::pose("start", &s.start)?;
    check::pose("goal", &s.goal)?;
    validate_shape("part", &s.part)?;
    if s.first.saturating_add(s.obstacles.len() as u64) > s.obstacles_total {
        return Err(invalid(
            "obstacles",
            Problem::Inconsistent("first + len(obstacles) ≤ obstacles_total"),
        ));
    }
    for (i, o) in s.obstacles.iter().enumerate() {
        let at = |e: Invalid| invalid(format!("obstacles[{i}].{}", e.field), e.problem);
        check::text("name", &o.name, false).map_err(at)?;
        check::pose("pose", &o.pose).map_err(at)?;
        validate_shape("shape", &o.shape).map_err(at)?;
    }
    Ok(())
}

fn validate_shape(field: &str, s: &Shape) -> Result<(), Invalid> {
    match s {
        Shape::Box { size } => {
            for x in size {
                check::finite(field, *x)?;
                if *x <= 0.0 {
                    return Err(invalid(field, Problem::Inconsistent("box edges > 0")));
                }
            }
            Ok(())
        }
        Shape::Mesh {
            triangles, chunks, ..
        } => {
            let needed = triangles.div_ceil(MESH_CHUNK_TRIANGLES as u64);
            if *chunks != needed {
                return Err(invalid(
                    field,
                    Problem::Inconsistent("chunks = ceil(triangles / 1024)"),
                ));
            }
            Ok(())
        }
    }
}

pub(crate) fn validate_chunk(c: &MeshChunk) -> Result<(), Invalid> {
    if c.chunk >= c.chunks {
        return Err(invalid("chunk", Problem::Inconsistent("chunk < chunks")));
    }
    if !c.positions.len().is_multiple_of(3) || !c.indices.len().is_multiple_of(3) {
        return Err(invalid(
            "positions",
            Problem::Inconsistent("positions and indices come in threes"),
        ));
    }
    check::count("indices", c.indices.len() / 3, MESH_CHUNK_TRIANGLES)?;
    check::count("positions", c.positions.len() / 3, 3 * MESH_CHUNK_TRIANGLES)?;
    if c.positions
        .iter()
        .any(|x| !x.is_finite() || x.abs() > check::MAX_COORDINATE_M as f32)
    {
        return Err(invalid("positions", Problem::NotFinite));
    }
    let vertices = (c.positions.len() / 3) as u64;
    if let Some(&i) = c.indices.iter().find(|&&i| u64::from(i) >= vertices) {
        return Err(invalid(
            "indices",
            Problem::NoSuchNode {
                index: u64::from(i),
                limit: vertices,
            },
        ));
    }
    Ok(())
}
