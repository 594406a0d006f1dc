//! The route operator, again and again: a person who reaches the end of the
//! route before the planner has joined start and goal goes back along it,
//! then forth again, as the paper's operators kept moving the part until
//! the planner had a solution. Each leg has its own tremor and errors.

use hrrtc_core::rng::Rng;
use hrrtc_core::{Config, Real};

use super::{Observation, Operator, RouteOperator, RouteParams};
use crate::handle::HandCommand;

pub struct BackAndForth {
    route: Vec<Config>,
    radius: Real,
    params: RouteParams,
    /// The return legs' seeds: a stream of their own, so that leg 2 of one
    /// run does not replay leg 1 of the run with the next seed.
    leg_seeds: Rng,
    legs_done: u64,
    leg: RouteOperator,
}

impl BackAndForth {
    /// `route` in scene poses, `radius` the part's (see [`RouteOperator::new`]).
    pub fn new(route: Vec<Config>, radius: Real, params: RouteParams, seed: u64) -> Self {
        let leg = RouteOperator::new(route.clone(), radius, params, seed);
        BackAndForth {
            route,
            radius,
            params,
            leg_seeds: Rng::new(seed ^ 0x4C45_4753),
            legs_done: 0,
            leg,
        }
    }

    /// Legs walked to their end so far (the first ends at the route's end).
    pub fn legs_done(&self) -> u64 {
        self.legs_done
    }
}

impl Operator for BackAndForth {
    fn act(&mut self, seen: &Observation) -> HandCommand {
        if self.leg.finished() {
            self.legs_done += 1;
            self.route.reverse();
            self.leg = RouteOperator::new(
                self.route.clone(),
                self.radius,
                self.params,
                self.leg_seeds.next_u64(),
            );
        }
        self.leg.act(seen)
    }

    /// Done with what a single route operator sets out to do: the route
    /// walked to its end once. It walks on all the same.
    fn finished(&self) -> bool {
        self.legs_done > 0
    }
}
