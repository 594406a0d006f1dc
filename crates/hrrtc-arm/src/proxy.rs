//! The proxy: the virtual part as a rigid body, moved by the virtual coupling
//! and by spring-damper contact forces, integrated by linearly implicit
//! (backward) Euler.
//!
//! Implicit integration (Baraff and Witkin, 1998) keeps a stiff contact on a
//! light part stable at 1 kHz whatever the number of contact points: the
//! 6×6 system (M + T·D + T²·K)·Δv = T·(F − T·K·v) is solved each tick, with
//! K and D the stiffness and damping of the coupling and of every active
//! contact point (Jᵢᵀ k Jᵢ, Jᵢ = [nᵢᵀ, (rᵢ × nᵢ)ᵀ]).
//!
//! Each pushing point also has Coulomb friction: against its sliding
//! velocity v_t, a force μ·f_n·v_t / max(|v_t|, v_s). Written as a damper
//! of coefficient μ·f_n / max(|v_t|, v_s) on the point's two tangent
//! directions, it goes into D, so even the stiff sticking regime stays
//! stable at 1 kHz.

use crate::field::shell_contacts::ShellContact;
use hrrtc_core::na::{Matrix6, UnitQuaternion, Vector3, Vector6};
use hrrtc_core::{Config, Real};

use crate::params::ContactParams;

/// A force and a torque (about the proxy's reference point for the proxy).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force: Vector3<Real>,
    pub torque: Vector3<Real>,
}

/// The coupling's pull on the proxy with its linearisation.
#[derive(Clone, Copy, Debug)]
pub struct CouplingLoad {
    pub wrench: Wrench,
    /// Effective translational and angular stiffness and damping (after
    /// saturation), scene units.
    pub k: Real,
    pub b: Real,
    pub k_rot: Real,
    pub b_rot: Real,
    /// The handle's velocity: the implicit step moves the spring's far end
    /// with it, else a proxy following a moving handle lags by v·T and the
    /// hand feels a drag of K·v·T that is an artefact of the integrator.
    pub handle_velocity: Vector3<Real>,
    pub handle_angular_velocity: Vector3<Real>,
}

/// The rigid body's state and constants.
#[derive(Clone, Debug)]
pub struct Proxy {
    pub pose: Config,
    pub velocity: Vector3<Real>,
    pub angular_velocity: Vector3<Real>,
    pub mass: Real,
    /// Isotropic inertia about the reference point (kg·m²): 0.4·m·r², a
    /// ball of the part's radius; good enough for a virtual part whose
    /// inertia only shapes how quickly it turns after the handle.
    pub inertia: Real,
    pub radius: Real,
    pub max_speed: Real,
}

/// What the contacts did during one step.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactLoad {
    /// Total contact wrench on the proxy, scene units.
    pub wrench: Wrench,
    /// Penetrating shell points.
    pub points: usize,
}

impl Proxy {
    pub fn new(pose: Config, mass: Real, radius: Real, max_speed: Real) -> Proxy {
        Proxy {
            pose,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            mass,
            inertia: 0.4 * mass * radius * radius,
            radius,
            max_speed,
        }
    }

    /// Advances by `dt` under the coupling and the shell contacts found at
    /// the current pose; returns the contact load applied.
    pub fn step(
        &mut self,
        dt: Real,
        coupling: &CouplingLoad,
        contacts: &[ShellContact],
        params: &ContactParams,
    ) -> ContactLoad {
        let v0 = self.twist();
        let mut system = Implicit::of_coupling(coupling);
        let points = system.add_contacts(self.pose.translation.vector, &v0, contacts, params);
        let f = &system.force;
        let load = ContactLoad {
            wrench: Wrench {
                force: Vector3::new(f[0], f[1], f[2]) - coupling.wrench.force,
                torque: Vector3::new(f[3], f[4], f[5]) - coupling.wrench.torque,
            },
            points,
        };
        let dv = system.solve(self.mass, self.inertia, dt, coupling, &v0);
        self.integrate(v0 + dv, dt);
        load
    }

    /// The velocity as one 6-vector: linear, then angular.
    fn twist(&self) -> Vector6<Real> {
        Vector6::new(
            self.velocity.x,
            self.velocity.y,
            self.velocity.z,
            self.angular_velocity.x,
            self.angular_velocity.y,
            self.angular_velocity.z,
        )
    }

    /// Takes the new velocity `v` (within the speed limits) and moves by it
    /// for `dt`.
    fn integrate(&mut self, v: Vector6<Real>, dt: Real) {
        let mut lin = Vector3::new(v[0], v[1], v[2]);
        let mut ang = Vector3::new(v[3], v[4], v[5]);
        // The speed limit bounds how far a shell point moves in one tick.
        lin = crate::params::saturate(lin, self.max_speed);
        ang = crate::params::saturate(ang, self.max_speed / self.radius.max(1.0e-3));
        self.velocity = lin;
        self.angular_velocity = ang;
        self.pose.translation.vector += lin * dt;
        self.pose.rotation = UnitQuaternion::new_normalize(
            (UnitQuaternion::from_scaled_axis(ang * dt) * self.pose.rotation).into_inner(),
        );
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self) -> Real {
        0.5 * self.mass * self.velocity.norm_squared()
            + 0.5 * self.inertia * self.angular_velocity.norm_squared()
    }

    /// Moves the proxy out of a too-deep penetration along `normal` and
    /// removes the velocity into the surface.
    pub fn push_out(&mut self, normal: &Vector3<Real>, distance: Real) {
        self.pose.translation.vector += normal * distance;
        let into = self.velocity.dot(normal);
        if into < 0.0 {
            self.velocity -= normal * into;
        }
    }
}

/// The linearly implicit step's terms: the wrench F on the proxy and the
/// stiffness K and damping D of everything pulling on it (the coupling,
/// then the contacts), in twist order (linear, then angular).
struct Implicit {
    force: Vector6<Real>,
    k: Matrix6<Real>,
    d: Matrix6<Real>,
}

impl Implicit {
    /// The coupling alone: its wrench, and its gains on the diagonal.
    fn of_coupling(coupling: &CouplingLoad) -> Implicit {
        let mut force = Vector6::zeros();
        let mut k = Matrix6::zeros();
        let mut d = Matrix6::zeros();
        for i in 0..3 {
            force[i] = coupling.wrench.force[i];
            force[i + 3] = coupling.wrench.torque[i];
            k[(i, i)] = coupling.k;
            k[(i + 3, i + 3)] = coupling.k_rot;
            d[(i, i)] = coupling.b;
            d[(i + 3, i + 3)] = coupling.b_rot;
        }
        Implicit { force, k, d }
    }

    /// Adds the spring-damper push and the friction of every penetrating
    /// shell point, for a proxy centred at `centre` moving at `v0`; returns
    /// how many points pushed.
    fn add_contacts(
        &mut self,
        centre: Vector3<Real>,
        v0: &Vector6<Real>,
        contacts: &[ShellContact],
        params: &ContactParams,
    ) -> usize {
        let penetrating = contacts.iter().filter(|c| c.depth > 0.0).count();
        // Per-point gains, averaged beyond the reference count.
        let share = 1.0 / (params.reference_points as Real).max(penetrating as Real);
        let (k, b) = (params.stiffness * share, params.damping * share);
        let mut points = 0;
        // Every active point has the same gains, so Σ JᵢᵀJᵢ is summed once
        // (as plain arrays: this loop runs over hundreds of points a tick).
        let mut jtj: [[Real; 6]; 6] = [[0.0; 6]; 6];
        let mut friction_d: [[Real; 6]; 6] = [[0.0; 6]; 6];
        for c in contacts.iter().filter(|c| c.depth > 0.0) {
            let n = c.normal.into_inner();
            let r = c.point.coords - centre;
            let rn = r.cross(&n);
            let j = [n.x, n.y, n.z, rn.x, rn.y, rn.z];
            let normal_speed: Real = (0..6).map(|a| j[a] * v0[a]).sum();
            // A contact pushes, never pulls: no force (and no stiffness) once
            // the damper would make it sticky.
            let magnitude = k * c.depth - b * normal_speed;
            if magnitude <= 0.0 {
                continue;
            }
            for a in 0..6 {
                self.force[a] += j[a] * magnitude;
                for (bb, slot) in jtj[a].iter_mut().enumerate() {
                    *slot += j[a] * j[bb];
                }
            }
            if params.friction > 0.0 {
                self.add_friction(&n, &r, v0, params, magnitude, &mut friction_d);
            }
            points += 1;
        }
        let jtj = Matrix6::from_fn(|a, bb| jtj[a][bb]);
        self.k += jtj * k;
        self.d += jtj * b + Matrix6::from_fn(|a, bb| friction_d[a][bb]);
        points
    }

    /// Coulomb friction of a point pushing with `magnitude` along `n` at
    /// `r` from the centre: a damper of μ·f_n / max(|v_t|, v_s) on the two
    /// tangent directions, the first along the sliding velocity.
    fn add_friction(
        &mut self,
        n: &Vector3<Real>,
        r: &Vector3<Real>,
        v0: &Vector6<Real>,
        params: &ContactParams,
        magnitude: Real,
        friction_d: &mut [[Real; 6]; 6],
    ) {
        let (w0, lin0) = (
            Vector3::new(v0[3], v0[4], v0[5]),
            Vector3::new(v0[0], v0[1], v0[2]),
        );
        let v_point = lin0 + w0.cross(r);
        let v_t = v_point - n * n.dot(&v_point);
        let speed = v_t.norm();
        let c_t = params.friction * magnitude / speed.max(params.stick_speed);
        let t1 = if speed > 1.0e-9 {
            v_t / speed
        } else {
            n.cross(&Vector3::x())
                .try_normalize(1.0e-6)
                .unwrap_or_else(|| n.cross(&Vector3::y()).normalize())
        };
        for t in [t1, n.cross(&t1)] {
            let rt = r.cross(&t);
            let jt = [t.x, t.y, t.z, rt.x, rt.y, rt.z];
            let slide: Real = (0..6).map(|a| jt[a] * v0[a]).sum();
            for a in 0..6 {
                self.force[a] -= c_t * slide * jt[a];
                for (bb, slot) in friction_d[a].iter_mut().enumerate() {
                    *slot += c_t * jt[a] * jt[bb];
                }
            }
        }
    }

    /// Δv of the step: (M + T·D + T²·K)·Δv = T·(F + T·(K_c·v_h − K·v)),
    /// with K_c·v_h the coupling's gains on the handle's velocity (the
    /// spring's far end moves with the handle).
    fn solve(
        &self,
        mass: Real,
        inertia: Real,
        dt: Real,
        coupling: &CouplingLoad,
        v0: &Vector6<Real>,
    ) -> Vector6<Real> {
        let mut m = Matrix6::zeros();
        for i in 0..3 {
            m[(i, i)] = mass;
            m[(i + 3, i + 3)] = inertia;
        }
        let a = m + self.d * dt + self.k * (dt * dt);
        let hv = &coupling.handle_velocity;
        let hw = &coupling.handle_angular_velocity;
        let ahead = Vector6::new(
            coupling.k * hv.x,
            coupling.k * hv.y,
            coupling.k * hv.z,
            coupling.k_rot * hw.x,
            coupling.k_rot * hw.y,
            coupling.k_rot * hw.z,
        );
        let rhs = (self.force + (ahead - self.k * v0) * dt) * dt;
        // A is symmetric positive definite (M > 0, K, D ≥ 0); Cholesky only
        // fails on NaN input, and then the proxy simply stops.
        a.cholesky().map(|c| c.solve(&rhs)).unwrap_or_else(|| -v0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::na::{Point3, Unit};

    fn params() -> ContactParams {
        crate::params::ArmParams::default().contact
    }

    fn idle() -> CouplingLoad {
        CouplingLoad {
            wrench: Wrench::default(),
            k: 0.0,
            b: 0.0,
            k_rot: 0.0,
            b_rot: 0.0,
            handle_velocity: Vector3::zeros(),
            handle_angular_velocity: Vector3::zeros(),
        }
    }

    #[test]
    fn a_penetrating_point_pushes_out_along_its_normal() {
        let mut p = Proxy::new(Config::identity(), 0.05, 0.1, 2.0);
        let c = ShellContact {
            index: 0,
            point: Point3::new(0.0, 0.0, -0.05),
            normal: Unit::new_normalize(Vector3::z()),
            depth: 0.001,
        };
        let load = p.step(1e-3, &idle(), &[c], &params());
        assert_eq!(load.points, 1);
        assert!(p.velocity.z > 0.0 && p.velocity.x.abs() < 1e-9);
        // Straight below the centre: no torque.
        assert!(p.angular_velocity.norm() < 1e-6);
    }

    /// A part pressed on the plane z = 0 by `down` (N) and pushed along x by
    /// `side` (N) for `seconds`: how far it moved along x (m).
    fn slide(down: Real, side: Real, seconds: Real, params: &ContactParams) -> Real {
        let mut p = Proxy::new(Config::translation(0.0, 0.0, 0.05), 0.05, 0.1, 2.0);
        let corners = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
            .map(|(a, b)| Point3::new(0.05 * a, 0.05 * b, -0.05));
        let push = CouplingLoad {
            wrench: Wrench {
                force: Vector3::new(side, 0.0, -down),
                torque: Vector3::zeros(),
            },
            ..idle()
        };
        for _ in 0..(seconds / 1e-3) as usize {
            let contacts: Vec<ShellContact> = corners
                .iter()
                .enumerate()
                .map(|(index, c)| {
                    let w = p.pose * c;
                    ShellContact {
                        index,
                        point: w,
                        normal: Unit::new_normalize(Vector3::z()),
                        depth: -w.z,
                    }
                })
                .collect();
            p.step(1e-3, &push, &contacts, params);
        }
        p.pose.translation.vector.x
    }

    #[test]
    fn friction_holds_a_push_below_mu_times_the_load_and_not_above() {
        let p = params();
        assert!((p.friction - 0.3).abs() < 1e-6);
        // 3 N down: friction can hold 0.9 N.
        let held = slide(3.0, 0.45, 1.0, &p);
        assert!(held.abs() < 1.0e-4, "crept {held} m under half the limit");
        let slid = slide(3.0, 1.8, 1.0, &p);
        assert!(slid > 0.05, "moved only {slid} m under twice the limit");
        // Without friction the small push slides too: the test can fail.
        let frictionless = ContactParams {
            friction: 0.0,
            ..params()
        };
        assert!(slide(3.0, 0.45, 1.0, &frictionless) > 0.05);
    }

    #[test]
    fn the_coupling_alone_settles_without_overshoot_growth() {
        let mut p = Proxy::new(Config::translation(0.01, 0.0, 0.0), 0.03, 0.1, 2.0);
        let (k, b) = (320.0, 3.2);
        let mut peak: Real = 0.0;
        for i in 0..2000 {
            let x = p.pose.translation.vector.x;
            let load = CouplingLoad {
                wrench: Wrench {
                    force: Vector3::new(-k * x - b * p.velocity.x, 0.0, 0.0),
                    torque: Vector3::zeros(),
                },
                k,
                b,
                k_rot: 0.0,
                b_rot: 0.0,
                handle_velocity: Vector3::zeros(),
                handle_angular_velocity: Vector3::zeros(),
            };
            p.step(1e-3, &load, &[], &params());
            if i > 1000 {
                peak = peak.max(x.abs());
            }
        }
        assert!(peak < 1e-4, "{peak}");
    }
}
