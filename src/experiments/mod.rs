//! The paper's experiments (section V, Tables I–III) with simulated
//! operators, for `hrrtc bench`.
//!
//! - [`lockstep`]: one run: the virtual arm, its operator and the planner in
//!   one process on a virtual clock.
//! - [`realtime`]: the same run on the wall clock, with the planner daemon
//!   and the arm over loopback.
//! - [`scenarios`]: the rows of each table; [`passage`]: issue 22's rows;
//!   [`contact`]: issue 23's.
//! - [`report`]: medians and spreads, the printed tables, CSV, OMPL's
//!   benchmark log and SVG plots.

pub mod contact;
pub mod lockstep;
pub mod passage;
pub mod realtime;
pub mod report;
pub mod scenarios;
