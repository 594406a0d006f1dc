//! The H-RRT-C planning core: everything hrrtc computes, with no async runtime
//! and no networking, so that the daemon, the virtual arm and the benchmarks
//! run the very same deterministic code.
//!
//! Reading order, following OMPL's and HPP's concepts:
//! - [`space`]: the configuration space SE(3) of the rigid part, its metric and
//!   interpolation; [`rng`]: the seeded random source.
//! - [`mesh`] and [`scene`]: the part and the obstacles, loaded from files;
//!   [`solidity`]: which meshes are solids and which only surfaces.
//! - [`collision`]: the validity checker, on [`obb_tree`], [`mesh_pair`] and
//!   [`triangle_distance`] between meshes; [`validation`]: edge (local path)
//!   validation that cannot tunnel; [`distance_field`] and [`point_shell`]:
//!   the voxmap-pointshell contact query of the haptic arm and operator state;
//!   [`union_boundary`]: depths inside piles of boxes, for the field.
//! - [`nn`]: nearest-neighbour search; [`roadmap`]: nodes, edges, connected
//!   components.
//! - [`planner`]: RRT and BiRRT, and `add_configuration`.
//! - [`path`]: solution paths and the random-shortcut optimizer; [`stats`]:
//!   quantiles and summaries of measurements.
//!
//! Then the paper's own contribution, in its order:
//! - [`operator`]: the operator state (q_device, contact, n_c, t_c, f_u, Δp).
//! - [`haptic_sampling`]: Algorithm 1 and equations 1–3, the sampling ellipse.
//! - [`contact_shooter`]: contact configurations from ellipse points (H-RRT-C)
//!   or plane points (I-RRT-C), settled on the surface.
//! - [`planner::InteractivePlanner`]: Algorithm 2, authority sharing with α.
//!
//! Units are SI (metres, radians). Poses are `Isometry3`: a translation and a
//! unit quaternion, in right-handed frames; on the wire and in files they are
//! written `position = [x, y, z]`, `orientation = [x, y, z, w]`.

pub mod collision;
pub mod contact_shooter;
pub mod distance_field;
pub mod files;
pub mod haptic_sampling;
pub mod mesh;
pub mod mesh_pair;
pub mod nn;
pub mod obb_tree;
pub mod operator;
pub mod path;
pub mod planner;
pub mod point_shell;
pub mod rng;
pub mod roadmap;
pub mod scene;
pub mod solidity;
pub mod space;
pub mod stats;
pub mod triangle_distance;
pub mod union_boundary;
pub mod validation;

/// parry3d's scalar type (`f32`).
pub use parry3d::math::Real;
/// The math library, re-exported from parry3d so the project has exactly one.
pub use parry3d::na;

/// A configuration of the rigid part: the pose of its frame in the scene frame.
pub type Config = na::Isometry3<Real>;
