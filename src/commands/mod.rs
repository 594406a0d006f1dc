//! The subcommands of `hrrtc`, one module each.

pub mod bench;
pub mod compare;
pub mod contact_samples;
pub mod demo;
pub mod figures;
pub mod figures_surfaces;
pub mod keygen;
pub mod plan;
pub mod status;
