//! The TOML schema of a scene file, as serde reads it (documented for users in
//! `scenes/README.md`). Nothing here is checked beyond its syntax: `Scene`
//! turns these records into validated geometry.

use serde::Deserialize;

use crate::Real;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub name: Option<String>,
    #[serde(default)]
    pub description: String,
    /// Edge-validation step δ (metres).
    pub resolution: Option<Real>,
    /// Maximum extension length of RRT/BiRRT (metres).
    pub range: Option<Real>,
    pub part: ShapeRecord,
    pub bounds: BoundsRecord,
    pub start: PoseRecord,
    pub goal: PoseRecord,
    #[serde(default)]
    pub obstacles: Vec<ObstacleRecord>,
    #[serde(default)]
    pub route: Vec<PoseRecord>,
    #[serde(default)]
    pub passages: Vec<PassageRecord>,
}

/// An opening the part goes through: a box whose x axis points the way
/// through.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassageRecord {
    pub name: Option<String>,
    /// Edge lengths (metres): depth along the way through, width, height.
    #[serde(rename = "box")]
    pub cuboid: [Real; 3],
    pub position: [Real; 3],
    #[serde(default = "identity")]
    pub orientation: [Real; 4],
}

/// A mesh file or a box primitive.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeRecord {
    /// Path of an OBJ or STL file, relative to the scene file.
    pub mesh: Option<String>,
    /// Multiplies the mesh coordinates (to metres).
    pub scale: Option<Real>,
    /// Edge lengths of a box centred on the pose (metres).
    #[serde(rename = "box")]
    pub cuboid: Option<[Real; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleRecord {
    pub name: Option<String>,
    #[serde(flatten)]
    pub shape: ShapeRecord,
    #[serde(default)]
    pub position: [Real; 3],
    #[serde(default = "identity")]
    pub orientation: [Real; 4],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsRecord {
    pub min: [Real; 3],
    pub max: [Real; 3],
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseRecord {
    pub position: [Real; 3],
    #[serde(default = "identity")]
    pub orientation: [Real; 4],
}

fn identity() -> [Real; 4] {
    [0.0, 0.0, 0.0, 1.0]
}
