//! Simulated operators: the person holding the handle, standing in for the
//! operators of the paper's experiments.
//!
//! An operator sees what a person at the device would (the handle, the part
//! on the screen, the force in the hand) and answers with a
//! [`HandCommand`]. [`PersonOperator`] is a person as the motor-control
//! literature describes one, who cannot thread the scenes' passages alone;
//! [`RouteOperator`], the "oracle", follows the scene's verified route with
//! tremor and lag but converging errors, and [`BackAndForth`] walks it
//! again and again; [`ReplayOperator`] plays back a
//! recorded device trajectory; [`StillOperator`] holds the handle still.

mod back_and_forth;
mod human;
mod person;
mod replay;
mod route;

pub use back_and_forth::BackAndForth;
pub use human::{Drift, HumanModel, Perception, Tremor};
pub use person::{PersonOperator, PersonParams};
pub use replay::ReplayOperator;
pub use route::{RouteOperator, RouteParams};

use hrrtc_core::na::{Isometry3, Vector3};
use hrrtc_core::{Config, Real};

use crate::handle::{HandCommand, HandImpedance, WorkspaceMap};
use crate::proxy::Wrench;

/// What the operator perceives at a tick (before any reaction lag, which
/// is the operator's own business).
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    pub time: f64,
    pub dt: Real,
    /// The handle in the device frame.
    pub handle: Isometry3<Real>,
    /// The force and torque in the hand (device frame).
    pub felt_force: Vector3<Real>,
    pub felt_torque: Vector3<Real>,
    /// The part as shown on the screen.
    pub proxy: Config,
    pub in_contact: bool,
    /// The normal of the surface the part is seen touching (scene frame =
    /// device axes): a person sees which face they are on.
    pub contact_normal: Option<Vector3<Real>>,
    pub map: WorkspaceMap,
}

pub trait Operator: Send {
    fn act(&mut self, seen: &Observation) -> HandCommand;

    /// Whether the operator has done what it set out to do.
    fn finished(&self) -> bool {
        false
    }
}

/// Holds the handle where it was first seen, optionally pushing with a
/// constant force (device frame): the test operator.
#[derive(Clone, Debug, Default)]
pub struct StillOperator {
    pub push: Vector3<Real>,
    anchor: Option<Isometry3<Real>>,
}

impl StillOperator {
    pub fn pushing(push: Vector3<Real>) -> StillOperator {
        StillOperator { push, anchor: None }
    }
}

impl Operator for StillOperator {
    fn act(&mut self, seen: &Observation) -> HandCommand {
        let target = *self.anchor.get_or_insert(seen.handle);
        HandCommand::Hold {
            target,
            push: Wrench {
                force: self.push,
                torque: Vector3::zeros(),
            },
            hand: HandImpedance::default(),
        }
    }
}
