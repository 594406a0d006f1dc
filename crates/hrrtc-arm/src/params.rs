//! The arm's parameters, with defaults a Haption Virtuose 6D 35-45 could
//! render and that are stable at the servo rate, and the check that they are.
//!
//! Units: device-side values (what the hand feels) are in device metres and
//! newtons; the scene side follows from the workspace scale `s` (scene metres
//! per device metre): a device stiffness K is K / s² in the scene, a device
//! mass m is m / s², forces scale by s (power is preserved: F_dev·v_dev =
//! F_scene·v_scene). Rotations are not scaled.
//!
//! Sources, as recorded in docs/DECISIONS.md:
//! - Virtuose 6D 35-45 (Haption datasheet, as recalled, not re-checked here):
//!   about 10 N continuous and 35 N peak force, 1 N·m continuous and about
//!   3 N·m peak torque, a workspace of the 45 cm sphere class. We saturate at
//!   the continuous values: a simulated operator leans on the arm for minutes.
//! - Passivity of a sampled spring-damper (Colgate and Schenkel, 1997):
//!   b > K·T/2 + |B|, with b the device's physical damping. Our simulated
//!   device has none of its own, so we require the damping rendered with each
//!   spring to exceed K·T/2 by a margin ([`ArmParams::check`]).
//! - Human arm endpoint stiffness of a few hundred N/m (Mussa-Ivaldi, Hogan
//!   and Bizzi, 1985), simple reaction time to touch about 150 ms,
//!   physiological tremor at 8–12 Hz with a few tenths of a millimetre.

use hrrtc_core::na::Vector3;
use hrrtc_core::scene::Scene;
use hrrtc_core::Real;

/// Everything that defines the simulated device, its coupling and contacts.
#[derive(Clone, Debug)]
pub struct ArmParams {
    /// Servo period (s); 1 ms for the Virtuose's 1 kHz loop.
    pub period: f64,
    pub device: DeviceLimits,
    pub coupling: CouplingParams,
    pub contact: ContactParams,
    pub proxy: ProxyParams,
    /// Scene metres per device metre.
    pub scale: Real,
    /// When false the device renders no force and the part is not stopped
    /// by obstacles: a non-actuated 6D mouse, whose part passed through
    /// obstacles and whose user "had no sense of environment" (paper,
    /// section IV).
    pub feedback: bool,
}

/// The Virtuose 6D 35-45's limits.
#[derive(Clone, Debug)]
pub struct DeviceLimits {
    /// Force saturation (N): the continuous rating.
    pub max_force: Real,
    /// Torque saturation (N·m): the continuous rating.
    pub max_torque: Real,
    /// Radius of the reachable sphere of the handle (device m).
    pub workspace_radius: Real,
    /// Apparent mass of handle plus hand (kg) and rotational inertia (kg·m²).
    pub handle_mass: Real,
    pub handle_inertia: Real,
}

/// The 6-DoF virtual coupling between handle and proxy, in device units.
#[derive(Clone, Debug)]
pub struct CouplingParams {
    pub stiffness: Real,         // N/m
    pub damping: Real,           // N·s/m
    pub angular_stiffness: Real, // N·m/rad
    pub angular_damping: Real,   // N·m·s/rad
}

/// Spring-damper contact of the proxy's point shell (scene units).
#[derive(Clone, Debug)]
pub struct ContactParams {
    /// Stiffness of a contact of `reference_points` or more shell points
    /// (N/m); fewer points are proportionally softer.
    pub stiffness: Real,
    pub damping: Real, // N·s/m, same scaling
    /// Above this many penetrating points, forces are averaged (McNeely et
    /// al.'s later "10-point" rule), so the contact stiffness no longer grows
    /// with the contact area.
    pub reference_points: usize,
    /// A penetration deeper than this is projected out at once (m): with the
    /// speed limit it bounds how deep a shell point can ever get, so a plate
    /// thicker than 2·(max_depth + max_speed·period) cannot be tunnelled.
    pub max_depth: Real,
    /// Shell points within this distance are reported as contact (m).
    pub report_distance: Real,
    /// Coulomb friction coefficient μ between the part and the obstacles:
    /// a point sliding at speed v feels μ·f_n against its motion. 0.3, the
    /// dry metal-on-metal value Whitney (1982, "Quasi-static assembly of
    /// compliantly supported rigid parts") uses for peg-in-hole jamming.
    pub friction: Real,
    /// Below this sliding speed (m/s) friction is viscous (μ·f_n·v/v_s), so
    /// sticking needs no switching: a point held by less than μ·f_n creeps
    /// at under this speed. An integration choice, not a property of the
    /// materials.
    pub stick_speed: Real,
}

/// The proxy: the virtual part, a rigid body.
#[derive(Clone, Debug)]
pub struct ProxyParams {
    /// Mass as felt at the handle (kg, device units); the scene mass is
    /// this / s².
    pub apparent_mass: Real,
    /// Speed limit of the proxy (scene m/s).
    pub max_speed: Real,
    /// Whether the reported pose is the proxy moved out of the surface it
    /// presses into (`surface_pose`), or the sunk proxy itself (the arm
    /// before issue 22, kept as an ablation).
    pub report_out_of_surface: bool,
}

impl Default for ArmParams {
    fn default() -> Self {
        ArmParams {
            period: 1.0e-3,
            device: DeviceLimits {
                max_force: 10.0,
                max_torque: 1.0,
                workspace_radius: 0.225,
                handle_mass: 0.3,
                handle_inertia: 3.0e-3,
            },
            coupling: CouplingParams {
                // A few kN/m is what desktop 6-DoF arms render crisply.
                stiffness: 2000.0,
                // ζ ≈ 0.5 with the default apparent proxy mass 0.2 kg:
                // 2·0.5·sqrt(2000·0.2) = 20; K·T/2 = 1 ≪ 20.
                damping: 20.0,
                angular_stiffness: 2.0,
                angular_damping: 0.02,
            },
            contact: ContactParams {
                // 50 kN/m: 0.1 mm under the 4 N a 10 N push becomes at s = 2.5.
                stiffness: 5.0e4,
                // K·T/2 = 25 < 70, and ζ ≈ 0.5 with a 0.1 kg part.
                damping: 70.0,
                reference_points: 10,
                max_depth: 0.002,
                report_distance: 0.0005,
                friction: 0.3,
                stick_speed: 1.0e-4,
            },
            proxy: ProxyParams {
                apparent_mass: 0.2,
                max_speed: 2.0,
                report_out_of_surface: true,
            },
            scale: 1.0,
            feedback: true,
        }
    }
}

/// A parameter set that would not be stable or not be renderable.
#[derive(Debug, thiserror::Error)]
#[error("arm parameters: {0}")]
pub struct ParamError(pub String);

impl ArmParams {
    /// Defaults with the workspace scaled so that the scene's start, goal
    /// and route fit in 90% of the device's reach around the bounds' centre.
    pub fn for_scene(scene: &Scene) -> ArmParams {
        let mut p = ArmParams::default();
        p.scale = scale_for(scene, p.device.workspace_radius);
        p
    }

    /// Scene-side translational coupling stiffness and damping.
    pub fn scene_coupling(&self) -> (Real, Real) {
        let s2 = self.scale * self.scale;
        (self.coupling.stiffness / s2, self.coupling.damping / s2)
    }

    /// The proxy's scene mass (kg).
    pub fn proxy_mass(&self) -> Real {
        self.proxy.apparent_mass / (self.scale * self.scale)
    }

    /// Refuses what would be unstable, not passive, or not a number.
    pub fn check(&self) -> Result<(), ParamError> {
        let t = self.period as Real;
        let all = [
            t,
            self.scale,
            self.device.max_force,
            self.device.max_torque,
            self.device.workspace_radius,
            self.device.handle_mass,
            self.device.handle_inertia,
            self.coupling.stiffness,
            self.coupling.damping,
            self.coupling.angular_stiffness,
            self.coupling.angular_damping,
            self.contact.stiffness,
            self.contact.damping,
            self.contact.max_depth,
            self.proxy.apparent_mass,
            self.proxy.max_speed,
        ];
        if !all.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(ParamError(format!(
                "every parameter must be positive and finite: {all:?}"
            )));
        }
        if !(self.contact.report_distance.is_finite() && self.contact.report_distance >= 0.0) {
            return Err(ParamError("report_distance must be >= 0".into()));
        }
        if self.contact.reference_points == 0 {
            return Err(ParamError("reference_points must be at least 1".into()));
        }
        // Colgate and Schenkel: the damping must dissipate the energy a
        // zero-order hold adds to a spring, K·T/2, with a 2× margin.
        for (what, k, b) in [
            ("coupling", self.coupling.stiffness, self.coupling.damping),
            (
                "angular coupling",
                self.coupling.angular_stiffness,
                self.coupling.angular_damping,
            ),
            ("contact", self.contact.stiffness, self.contact.damping),
        ] {
            if 2.0 * k * t / 2.0 > b {
                return Err(ParamError(format!(
                    "{what}: stiffness {k} at period {t} s needs damping above 2·K·T/2 = {}, got {b}",
                    k * t
                )));
            }
        }
        // The explicit handle integration: ω·T well below 2.
        let w = (self.coupling.stiffness / self.device.handle_mass).sqrt() * t;
        if w > 0.5 {
            return Err(ParamError(format!(
                "coupling too stiff for the handle mass at this period (ω·T = {w})"
            )));
        }
        Ok(())
    }

    /// The device's force limit applied to a force (N).
    pub fn saturate_force(&self, f: Vector3<Real>) -> Vector3<Real> {
        saturate(f, self.device.max_force)
    }

    pub fn saturate_torque(&self, t: Vector3<Real>) -> Vector3<Real> {
        saturate(t, self.device.max_torque)
    }
}

/// `v` scaled down to length at most `max`.
pub fn saturate(v: Vector3<Real>, max: Real) -> Vector3<Real> {
    let n = v.norm();
    if n > max && n.is_finite() {
        v * (max / n)
    } else if n.is_finite() {
        v
    } else {
        Vector3::zeros()
    }
}

fn scale_for(scene: &Scene, radius: Real) -> Real {
    let centre = hrrtc_core::na::center(&scene.space.min, &scene.space.max);
    let reach = [scene.start, scene.goal]
        .iter()
        .chain(&scene.route)
        .map(|q| (q.translation.vector - centre.coords).norm())
        .fold(0.0, Real::max);
    (reach / (0.9 * radius)).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_the_passivity_check_and_bad_values_fail_it() {
        ArmParams::default().check().unwrap();
        let mut p = ArmParams::default();
        p.coupling.damping = 0.5; // below 2·K·T/2 = 2
        assert!(p.check().unwrap_err().to_string().contains("coupling"));
        let mut p = ArmParams::default();
        p.contact.stiffness = Real::NAN;
        assert!(p.check().is_err());
        let p = ArmParams {
            period: 0.02, // 50 Hz: the handle spring would ring
            ..ArmParams::default()
        };
        assert!(p.check().is_err());
    }

    #[test]
    fn saturation_keeps_direction() {
        let f = saturate(Vector3::new(30.0, 40.0, 0.0), 10.0);
        assert!((f.norm() - 10.0).abs() < 1e-4 && (f.x - 6.0).abs() < 1e-4);
        assert_eq!(
            saturate(Vector3::new(Real::NAN, 0.0, 0.0), 10.0),
            Vector3::zeros()
        );
    }
}
