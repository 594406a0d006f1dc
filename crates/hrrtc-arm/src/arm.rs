//! The virtual arm: one servo tick as a pure step on a virtual clock.
//!
//! A tick: the operator acts on what it perceives; the handle moves under the
//! hand and the last feedback; the virtual coupling pulls the proxy; the
//! proxy moves under the coupling and the contacts found at its pose; the
//! contacts are found again at the new pose (one distance-field probe per
//! tick); the feedback for the next tick is the coupling's reaction plus any
//! external guidance, saturated. Everything is deterministic for a seed, so
//! benchmarks and tests run it in lockstep, and [`crate::servo::ServoLoop`]
//! runs the same step in real time.

use std::sync::Arc;

use crate::field::distance_field::{
    reachable_region, DistanceField, FieldError, BRICK, DEFAULT_CELL,
};
use crate::field::point_shell::{PointShell, DEFAULT_SPACING};
use crate::field::shell_contacts::ShellContacts;
use hrrtc_core::na::{Point3, Unit, Vector3};
use hrrtc_core::scene::Scene;
use hrrtc_core::{Config, Real};

use crate::coupling::{HandleMotion, VirtualCoupling};
use crate::handle::{Handle, WorkspaceMap};
use crate::operator::{Observation, Operator};
use crate::params::{ArmParams, ParamError};
use crate::proxy::{Proxy, Wrench};
use crate::state::{ContactReport, DeviceState};
use crate::surface_pose::out_of_surface;

/// The static, shareable part of a scene for the arm: its distance field
/// and the part's point shell, built once.
#[derive(Debug)]
pub struct ArmWorld {
    pub name: String,
    pub field: DistanceField,
    pub shell: PointShell,
    /// Centre of the scene's bounds: where the device's origin maps to.
    pub centre: Point3<Real>,
    pub part_radius: Real,
}

impl ArmWorld {
    /// The field at the core's default cell and the default point shell.
    pub fn build(scene: &Scene) -> Result<ArmWorld, FieldError> {
        let mut w = ArmWorld::with_resolution(scene, DEFAULT_CELL, DEFAULT_SPACING)?;
        w.shell = PointShell::for_part(&scene.part_mesh);
        Ok(w)
    }

    /// A field of `cell` (band of two cells) and a shell of `spacing`
    /// (metres): coarser ones make quick tests.
    pub fn with_resolution(
        scene: &Scene,
        cell: Real,
        spacing: Real,
    ) -> Result<ArmWorld, FieldError> {
        let band = 2.0 * cell;
        let region = reachable_region(&scene.space, band + BRICK as Real * cell);
        Ok(ArmWorld {
            name: scene.name.clone(),
            field: DistanceField::build(&scene.world, region, cell, band)?,
            shell: PointShell::sample(&scene.part_mesh, spacing),
            centre: hrrtc_core::na::center(&scene.space.min, &scene.space.max),
            part_radius: scene.space.radius,
        })
    }
}

/// Running totals for the end-of-run summary.
#[derive(Clone, Copy, Debug, Default)]
pub struct ArmStats {
    pub ticks: u64,
    pub contact_ticks: u64,
    /// Sum of |contact force| (device N) over contact ticks.
    pub contact_force_sum: f64,
    pub max_penetration: Real,
    /// Ticks where a penetration beyond `max_depth` was projected out.
    pub projections: u64,
}

impl ArmStats {
    pub fn contact_time(&self, period: f64) -> f64 {
        self.contact_ticks as f64 * period
    }

    pub fn mean_contact_force(&self) -> f64 {
        if self.contact_ticks == 0 {
            0.0
        } else {
            self.contact_force_sum / self.contact_ticks as f64
        }
    }
}

pub struct VirtualArm {
    world: Arc<ArmWorld>,
    params: ArmParams,
    map: WorkspaceMap,
    coupling: VirtualCoupling,
    handle: Handle,
    handle_scene: Config,
    proxy: Proxy,
    contacts: ShellContacts,
    feedback: Wrench,
    guidance: Wrench,
    seq: u64,
    last: DeviceState,
    pub stats: ArmStats,
}

impl VirtualArm {
    /// An arm whose proxy and handle both start at `start` (scene pose).
    pub fn new(
        world: Arc<ArmWorld>,
        params: ArmParams,
        start: Config,
    ) -> Result<VirtualArm, ParamError> {
        VirtualArm::with_handle(world, params, start, start)
    }

    /// An arm with the proxy at `proxy` and the handle at `handle` (scene).
    pub fn with_handle(
        world: Arc<ArmWorld>,
        params: ArmParams,
        proxy: Config,
        handle: Config,
    ) -> Result<VirtualArm, ParamError> {
        params.check()?;
        let map = WorkspaceMap {
            centre: world.centre,
            scale: params.scale,
            radius: params.device.workspace_radius,
        };
        let body = Proxy::new(
            proxy,
            params.proxy_mass(),
            world.part_radius,
            params.proxy.max_speed,
        );
        let mut contacts = ShellContacts::default();
        contacts.update(
            &world.field,
            &world.shell,
            &proxy,
            params.contact.report_distance,
        );
        let mut arm = VirtualArm {
            coupling: VirtualCoupling::new(&params),
            handle: Handle::at(map.to_device(&handle)),
            handle_scene: handle,
            proxy: body,
            contacts,
            feedback: Wrench::default(),
            guidance: Wrench::default(),
            seq: 0,
            last: blank_state(proxy, handle),
            stats: ArmStats::default(),
            world,
            params,
            map,
        };
        arm.last.contact = arm.report(&Wrench::default());
        Ok(arm)
    }

    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    pub fn world(&self) -> &Arc<ArmWorld> {
        &self.world
    }

    pub fn map(&self) -> &WorkspaceMap {
        &self.map
    }

    /// The latest state (the initial one, seq 0, before any tick).
    pub fn state(&self) -> &DeviceState {
        &self.last
    }

    pub fn proxy(&self) -> &Proxy {
        &self.proxy
    }

    pub fn handle(&self) -> &Handle {
        &self.handle
    }

    /// An external guidance wrench (device frame, N and N·m), added to what
    /// the hand feels from the next tick on (the daemon's feedback stream).
    pub fn set_guidance(&mut self, guidance: Wrench) {
        let finite = guidance
            .force
            .iter()
            .chain(guidance.torque.iter())
            .all(|v| v.is_finite());
        self.guidance = if finite { guidance } else { Wrench::default() };
    }

    /// One servo tick of `params.period` seconds.
    pub fn step(&mut self, operator: &mut dyn Operator) -> DeviceState {
        let dt = self.params.period as Real;
        let seen = Observation {
            time: self.last.time,
            dt,
            handle: self.handle.pose,
            felt_force: self.feedback.force,
            felt_torque: self.feedback.torque,
            proxy: self.proxy.pose,
            in_contact: self.last.contact.is_some(),
            contact_normal: self.last.contact.map(|c| c.normal.into_inner()),
            map: self.map,
        };
        let command = operator.act(&seen);
        self.seq += 1;

        let handle_scene = self
            .handle
            .step(dt, &command, &self.feedback, &self.map, &self.params);
        let motion = HandleMotion::between(&self.handle_scene, &handle_scene, dt);
        self.handle_scene = handle_scene;
        let coupling = self.coupling.evaluate(&motion, &self.proxy);
        let before = self.proxy.pose.translation.vector;
        // A 6D mouse has no collision response: the part follows the hand
        // through obstacles, as the paper's mouse did (section IV). Contact
        // is still found, and reported, for what the screen shows.
        let contacts: &[crate::field::shell_contacts::ShellContact] = if self.params.feedback {
            &self.contacts.contacts
        } else {
            &[]
        };
        let load = self
            .proxy
            .step(dt, &coupling.load, contacts, &self.params.contact);

        let p = &self.params.contact;
        let w = &self.world;
        self.contacts
            .update(&w.field, &w.shell, &self.proxy.pose, p.report_distance);
        if self.params.feedback {
            self.project_out_deep_penetration();
        }
        // What the planner is told: the part out of the surface, unless
        // the sunk proxy is asked for (or there is no contact response).
        let reported = if self.params.feedback && self.params.proxy.report_out_of_surface {
            out_of_surface(&self.proxy.pose, &self.contacts.contacts, self.proxy.radius)
        } else {
            self.proxy.pose
        };

        self.feedback = if self.params.feedback {
            Wrench {
                force: self
                    .params
                    .saturate_force(self.guidance.force - coupling.operator.force),
                torque: self
                    .params
                    .saturate_torque(self.guidance.torque - coupling.operator.torque),
            }
        } else {
            Wrench::default()
        };

        let contact_force = Wrench {
            force: load.wrench.force * self.params.scale,
            torque: load.wrench.torque,
        };
        let contact = self.report(&contact_force);
        self.stats.ticks += 1;
        if let Some(c) = &contact {
            self.stats.contact_ticks += 1;
            self.stats.contact_force_sum += c.force.norm() as f64;
            self.stats.max_penetration = self.stats.max_penetration.max(c.depth);
        }
        self.last = DeviceState {
            time: self.seq as f64 * self.params.period,
            seq: self.seq,
            proxy: reported,
            handle: self.handle_scene,
            force: coupling.operator.force,
            torque: coupling.operator.torque,
            feedback_force: self.feedback.force,
            feedback_torque: self.feedback.torque,
            contact,
            delta_p: self.proxy.pose.translation.vector - before,
        };
        self.last
    }

    /// A shell point deeper than `max_depth` is projected back to it along
    /// its normal: with the speed limit this bounds every depth, so thin
    /// plates cannot be tunnelled whatever the approach speed.
    fn project_out_deep_penetration(&mut self) {
        let max_depth = self.params.contact.max_depth;
        let Some(deepest) = self.contacts.deepest().copied() else {
            return;
        };
        if deepest.depth <= max_depth {
            return;
        }
        let n = deepest.normal.into_inner();
        let push = deepest.depth - max_depth;
        self.proxy.push_out(&n, push);
        for c in &mut self.contacts.contacts {
            c.point += n * push;
            c.depth -= c.normal.dot(&n) * push;
        }
        self.stats.projections += 1;
    }

    fn report(&self, contact_force: &Wrench) -> Option<ContactReport> {
        let deepest = self.contacts.deepest()?;
        let normal = Unit::try_new(contact_force.force, 1.0e-6).unwrap_or(deepest.normal);
        Some(ContactReport {
            point: deepest.point,
            normal,
            depth: deepest.depth,
            points: self.contacts.contacts.len(),
            force: contact_force.force,
        })
    }

    /// Kinetic energy of proxy and handle (J), for stability checks.
    pub fn kinetic_energy(&self) -> Real {
        let d = &self.params.device;
        self.proxy.kinetic_energy()
            + 0.5 * d.handle_mass * self.handle.velocity.norm_squared()
            + 0.5 * d.handle_inertia * self.handle.angular_velocity.norm_squared()
    }
}

/// The state before any tick: no force, no contact, no motion.
pub(crate) fn blank_state(proxy: Config, handle: Config) -> DeviceState {
    DeviceState {
        time: 0.0,
        seq: 0,
        proxy,
        handle,
        force: Vector3::zeros(),
        torque: Vector3::zeros(),
        feedback_force: Vector3::zeros(),
        feedback_torque: Vector3::zeros(),
        contact: None,
        delta_p: Vector3::zeros(),
    }
}
