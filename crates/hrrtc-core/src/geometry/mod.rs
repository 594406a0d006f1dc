//! The geometry planning stands on: the part and obstacle meshes, which of
//! them are solids, and the validity checker with its bounding-volume trees
//! and exact triangle distances.
//!
//! - [`mesh`]: triangle meshes read from files; [`solidity`]: which meshes
//!   enclose a volume and which are only surfaces (open CAD shells).
//! - [`collision`]: the validity checker (`CollisionWorld`), on
//!   [`obb_tree`] (oriented bounding-box trees), [`mesh_pair`] (tree against
//!   tree) and [`triangle_distance`] (exact triangle–triangle distance).

pub mod collision;
pub mod mesh;
pub mod mesh_pair;
pub mod obb_tree;
pub mod solidity;
pub mod triangle_distance;
