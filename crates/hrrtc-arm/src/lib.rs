//! The virtual haptic arm: a simulated Haption Virtuose 6D 35-45 for users
//! without one, run in-process on a virtual clock (tests, benchmarks) or in
//! real time on its own servo thread.
//!
//! Reading order:
//! - [`params`]: the device, coupling, contact and proxy parameters, their
//!   sources, and the stability (passivity) check.
//! - [`handle`]: the device side, the hand's impedance and the map from the
//!   device workspace to the scene; [`coupling`]: the 6-DoF virtual coupling;
//!   [`proxy`]: the part as a rigid body with spring-damper contacts;
//!   [`surface_pose`]: the pose reported in contact, out of the surface.
//! - [`arm`]: one servo tick ([`VirtualArm::step`]); [`state`]: the device
//!   state it produces; [`servo`]: the real-time loop and its hooks for a
//!   networking layer; [`net`]: the arm as a device of the planner daemon
//!   over ZeroMQ, and [`wire`]: its states and feedback as the protocol
//!   carries them.
//! - [`operator`]: simulated operators (route, replay, still);
//!   [`record`]: the trajectory file format.
//! - [`bench`]: the measurements behind docs/BENCHMARKS.md.
//!
//! - [`field`]: the arm's contact physics, a distance field of the obstacles
//!   probed by the part's point shell (the voxmap-pointshell approach).

pub mod arm;
pub mod bench;
pub mod coupling;
pub mod field;
pub mod handle;
pub mod net;
pub mod operator;
pub mod params;
pub mod proxy;
pub mod record;
pub mod servo;
pub mod state;
pub mod surface_pose;
pub mod wire;

pub use arm::{ArmWorld, VirtualArm};
pub use params::ArmParams;
pub use state::{ContactReport, DeviceState};
