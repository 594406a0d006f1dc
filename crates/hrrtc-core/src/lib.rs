//! The H-RRT-C planning core: everything hrrtc computes, with no async runtime
//! and no networking, so that the daemon, the virtual arm and the benchmarks
//! run the very same deterministic code.
//!
//! Reading order, following OMPL's and HPP's concepts:
//! - [`space`]: the configuration space SE(3) of the rigid part, its metric and
//!   interpolation; [`rng`]: the seeded random source.
//! - [`geometry`]: meshes, which of them are solids, and the validity
//!   checker on OBB trees and exact triangle distances; [`scene`]: the part
//!   and the obstacles, loaded from files.
//! - [`validation`]: edge (local path) validation that cannot tunnel.
//! - [`nn`]: nearest-neighbour search; [`roadmap`]: nodes, edges, connected
//!   components.
//! - [`planner`]: RRT and BiRRT, and `add_configuration`.
//! - [`path`]: solution paths and the random-shortcut optimizer; [`stats`]:
//!   quantiles and summaries of measurements.
//!
//! Then the paper's own contribution, in one folder, [`contact`]: the
//! operator state, the sampling ellipse with equations 1–3, the contact
//! shooters, HapticSampling (Algorithm 1) and the interactive planner
//! (Algorithm 2).
//!
//! The haptic arm's own contact physics (its distance field and point
//! shell) is not here: it lives with the arm, in `hrrtc-arm`.
//!
//! Units are SI (metres, radians). Poses are `Isometry3`: a translation and a
//! unit quaternion, in right-handed frames; on the wire and in files they are
//! written `position = [x, y, z]`, `orientation = [x, y, z, w]`.

pub mod contact;
pub mod files;
pub mod geometry;
pub mod nn;
pub mod path;
pub mod planner;
pub mod projection;
pub mod rng;
pub mod roadmap;
pub mod scene;
pub mod space;
pub mod stats;
pub mod validation;

/// parry3d's scalar type (`f32`).
pub use parry3d::math::Real;
/// The math library, re-exported from parry3d so the project has exactly one.
pub use parry3d::na;

/// A configuration of the rigid part: the pose of its frame in the scene frame.
pub type Config = na::Isometry3<Real>;
