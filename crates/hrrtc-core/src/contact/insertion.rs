//! Insertion probes: where the operator presses the part against a wall
//! at an opening's mouth, the planner squares the part to that wall and
//! tries to push it straight in (hrrtc's, issue 22).
//!
//! Why: the simulated person, like a person, jams where the part must be
//! turned and lined up to enter an opening (the tube's mouth, a plate's
//! hole, a slot), never inside one; there the paper's contact samples keep
//! the part on the wall's face, and the roadmap's random search does not go
//! through either (docs/RESULTS.md, issue 23's rows). Assembly by hand and
//! by compliant robots enters an opening the same way: the part is first
//! lined up with the hole's axis, which for an opening in a wall is the
//! wall's normal, then slid across the face, then pushed in (Whitney,
//! "Quasi-static assembly of compliantly supported rigid parts", J. Dyn.
//! Sys. Meas. Control 104, 1982: the chamferless insertion phases;
//! Mason, "Compliance and force control for computer controlled
//! manipulators", IEEE SMC 11, 1981).
//!
//! A probe, for the operator at q_device in contact:
//! - **the wall**: of the surfaces the part touches (and the paper's
//!   sampling plane), the one the part meets most end-on: whose normal n
//!   one of the part's frame axes (for a bar or a plate, its principal
//!   axes) is most nearly parallel to, each axis weighed by the part's
//!   length along it. At a mouth that is usually the wall around the
//!   opening, which the part's long axis meets nearly square, rather than
//!   an inner face of the opening one of its short axes lies along;
//! - **square**: that axis is turned onto −n by the smallest rotation;
//!   then, when the touched obstacle is a box with an axis in the wall's
//!   plane (a box's edges, which for a wall of boxes are the opening's
//!   edges too), the part is rolled about n by the smallest angle that
//!   lines one of its other axes up with one of them (a mesh keeps the
//!   operator's roll);
//! - **place**: the part's centre stays where the operator holds it but
//!   for its distance from the wall, which leaves δ in front of the leading
//!   face, and a lateral offset drawn in the wall's plane with σ
//!   [`LATERAL_SIGMA`] per axis (how far a jammed part's centre is from the
//!   opening's axis);
//! - **push**: the part is moved straight along −n by [`DEPTH_RADII`] part
//!   radii, or to the scene's bounds if they come first ([`Probe::within`]);
//!   the planner keeps the motion up to the first collision, as an RRT
//!   extension does.

use super::operator::OperatorState;
use crate::geometry::collision::CollisionWorld;
use crate::na::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use crate::rng::Rng;
use crate::space::ConfigSpace;
use crate::{Config, Real};

/// How far a probe pushes, in part radii: a part must travel its own
/// length (up to two radii) plus the wall's thickness to be through it.
pub const DEPTH_RADII: Real = 4.0;
/// The lateral offset's standard deviation per axis of the wall's plane
/// (m): a bar jammed 10° off at an opening's rim has its centre 14 mm off
/// the opening's axis; the simulated person's own lateral error is 3 mm.
pub const LATERAL_SIGMA: Real = 0.015;
/// A frame axis of the obstacle lies in the wall's plane when its cosine
/// with the normal is below this.
const IN_PLANE: Real = 0.1;

/// One probe: the squared part in front of the wall, and where the push
/// aims.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    pub entry: Config,
    pub target: Config,
}

impl Probe {
    /// The probe with its push cut where the part's reference point would
    /// leave `space`'s bounds (a push from a wall near the scene's edge,
    /// or turned towards it, is kept up to there instead of refused).
    pub fn within(&self, space: &ConfigSpace) -> Probe {
        let (e, d) = (
            self.entry.translation.vector,
            self.target.translation.vector - self.entry.translation.vector,
        );
        let t = (0..3)
            .filter(|&i| d[i] != 0.0)
            .map(|i| {
                let bound = if d[i] > 0.0 {
                    space.max[i]
                } else {
                    space.min[i]
                };
                (bound - e[i]) / d[i]
            })
            .fold(1.0, Real::min)
            .max(0.0);
        // Clamped too: `e + d·t` can round one step past the bound, and
        // `ConfigSpace::contains` would refuse it.
        let end = Vector3::from_fn(|i, _| (e[i] + d[i] * t).clamp(space.min[i], space.max[i]));
        Probe {
            target: Isometry3::from_parts(Translation3::from(end), self.entry.rotation),
            ..*self
        }
    }
}

/// A wall a probe may square the part to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// A point of its plane.
    pub point: Point3<Real>,
    /// Out of the wall, towards the part.
    pub normal: Unit<Vector3<Real>>,
    /// The touched obstacle, whose frame the part is rolled to.
    pub obstacle: usize,
}

/// The part's extents along its frame axes, prepared once per planner.
#[derive(Clone, Debug)]
pub struct Insertion {
    /// For axis i and sign s (index 0: +, 1: −), the largest s·v_i over
    /// the part's vertices: how far its face on that side lies.
    extent: [[Real; 2]; 3],
    /// The gap left between the wall's plane and the leading face (m).
    gap: Real,
    depth: Real,
    /// The rotation of each box obstacle's frame (`None` for a mesh, whose
    /// frame is its file's and says nothing of its openings).
    frames: Vec<Option<UnitQuaternion<Real>>>,
}

impl Insertion {
    /// Probes for the part of `world`, of radius `radius`, leaving `gap`
    /// (the planner's δ) in front of the wall.
    pub fn new(world: &CollisionWorld, gap: Real, radius: Real) -> Self {
        let mut extent: [[Real; 2]; 3] = [[0.0; 2]; 3];
        for v in &world.part.vertices {
            for (i, e) in extent.iter_mut().enumerate() {
                e[0] = e[0].max(v[i]);
                e[1] = e[1].max(-v[i]);
            }
        }
        Insertion {
            extent,
            gap,
            depth: DEPTH_RADII * radius,
            frames: world
                .obstacles
                .iter()
                .map(|o| o.solid.is_box.then_some(o.pose.rotation))
                .collect(),
        }
    }

    /// The wall of `state` the part meets most end-on (see the module
    /// documentation); `None` out of contact. Of equal ones, the last.
    pub fn wall(&self, state: &OperatorState) -> Option<Wall> {
        let contact = state.contact?;
        let plane = Wall {
            point: contact.plane_point,
            normal: contact.normal,
            obstacle: contact.obstacle,
        };
        let touched = state.touched.iter().map(|s| Wall {
            point: s.point,
            normal: s.normal,
            obstacle: s.obstacle,
        });
        let r = state.q_device.rotation;
        // Each axis weighs by the part's length along it, so that a bar
        // turned 10° at a hole's mouth squares to the wall its long axis
        // meets (0.08 m × cos 10°), not to the hole's inner face its short
        // axis lies along (0.025 m × cos 0°).
        let end_on = |w: &Wall| {
            (0..3)
                .map(|i| {
                    let length = self.extent[i][0] + self.extent[i][1];
                    length * (r * Vector3::ith(i, 1.0)).dot(&w.normal).abs()
                })
                .fold(0.0, Real::max)
        };
        std::iter::once(plane)
            .chain(touched)
            .max_by(|a, b| end_on(a).total_cmp(&end_on(b)))
    }

    /// A probe for the operator at `q_device` against `wall`.
    pub fn draw(&self, q_device: &Config, wall: &Wall, rng: &mut Rng) -> Probe {
        let n = wall.normal;
        let (axis, sign, squared) = square(&q_device.rotation, &-n);
        let rotation = match self.frames.get(wall.obstacle).copied().flatten() {
            Some(frame) => roll_to(&squared, &n, &frame, axis),
            None => squared,
        };
        let lead = self.extent[axis][usize::from(sign < 0.0)];
        let held = Point3::from(q_device.translation.vector);
        let height = (held - wall.point).dot(&n);
        let (u, v) = plane_axes(&n);
        let lateral = u * (LATERAL_SIGMA * rng.normal()) + v * (LATERAL_SIGMA * rng.normal());
        let centre = held + n.into_inner() * (lead + self.gap - height) + lateral;
        let entry = Isometry3::from_parts(Translation3::from(centre.coords), rotation);
        let push = -n.into_inner() * self.depth;
        let target = Isometry3::from_parts(Translation3::from(centre.coords + push), rotation);
        Probe { entry, target }
    }
}

/// Two unit vectors spanning the plane normal to `n`.
fn plane_axes(n: &Unit<Vector3<Real>>) -> (Vector3<Real>, Vector3<Real>) {
    let u = super::surface::tangent_of(n).into_inner();
    (u, n.cross(&u))
}

/// The smallest rotation of `r` that turns one of the part's frame axes
/// onto `inward`: the axis (0–2), its sign, and the rotation.
fn square(
    r: &UnitQuaternion<Real>,
    inward: &Unit<Vector3<Real>>,
) -> (usize, Real, UnitQuaternion<Real>) {
    let (axis, sign) = (0..3)
        .flat_map(|i| [(i, 1.0), (i, -1.0)])
        .max_by(|a, b| {
            let c = |&(i, s): &(usize, Real)| s * (r * Vector3::ith(i, 1.0)).dot(inward);
            c(a).total_cmp(&c(b))
        })
        .unwrap_or((0, 1.0));
    let world_axis = r * Vector3::ith(axis, sign);
    let turn = UnitQuaternion::rotation_between(&world_axis, inward)
        .unwrap_or_else(UnitQuaternion::identity);
    (axis, sign, turn * r)
}

/// `r` (whose axis `axis` lies along the normal) rolled about `normal` by
/// the smallest angle that lines one of its two other axes up with an axis
/// of `frame` in the wall's plane; `r` when `frame` has none there.
fn roll_to(
    r: &UnitQuaternion<Real>,
    normal: &Unit<Vector3<Real>>,
    frame: &UnitQuaternion<Real>,
    axis: usize,
) -> UnitQuaternion<Real> {
    let mut best: Option<Real> = None;
    for j in 0..3 {
        let b = frame * Vector3::ith(j, 1.0);
        if b.dot(normal).abs() >= IN_PLANE {
            continue;
        }
        let b = b - normal.into_inner() * b.dot(normal);
        for i in (0..3).filter(|&i| i != axis) {
            let a = r * Vector3::ith(i, 1.0);
            // The signed angle about the normal from a to b, folded into
            // [−45°, 45°]: the axes are lines, and either other axis will do.
            let angle = a.cross(&b).dot(normal).atan2(a.dot(&b));
            let quarter = std::f32::consts::FRAC_PI_2 as Real;
            let folded = angle - quarter * (angle / quarter).round();
            if best.is_none_or(|x| folded.abs() < x.abs()) {
                best = Some(folded);
            }
        }
    }
    match best {
        Some(angle) => UnitQuaternion::from_axis_angle(normal, angle) * r,
        None => *r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bar 0.16 × 0.05 × 0.05 m, long along x, before a wall of boxes
    /// turned by `frame`.
    fn insertion(frame: UnitQuaternion<Real>) -> Insertion {
        Insertion {
            extent: [[0.08, 0.08], [0.025, 0.025], [0.025, 0.025]],
            gap: 0.003,
            depth: 0.35,
            frames: vec![Some(frame)],
        }
    }

    fn wall(normal: Vector3<Real>, point: Point3<Real>) -> Wall {
        Wall {
            point,
            normal: Unit::new_normalize(normal),
            obstacle: 0,
        }
    }

    #[test]
    fn a_tilted_bar_is_squared_to_the_wall_and_rolled_to_its_edges() {
        // A wall at x = 0.5 facing −x (the part comes from −x), its boxes
        // turned 30° about x: the opening's edges are turned so.
        let frame =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f32::consts::FRAC_PI_6);
        let w = wall(-Vector3::x(), Point3::new(0.5, 0.3, 0.1));
        // The operator holds the bar 20° off in yaw, 8° in pitch and 12°
        // in roll, its centre 0.1 m before the wall.
        let held = UnitQuaternion::from_euler_angles(0.21, 0.14, 0.35);
        let q = Isometry3::from_parts(Translation3::new(0.4, 0.01, -0.02), held);
        let mut rng = Rng::new(1);
        let probes: Vec<Probe> = (0..2000)
            .map(|_| insertion(frame).draw(&q, &w, &mut rng))
            .collect();
        for p in &probes {
            let r = p.entry.rotation;
            let long = r * Vector3::x();
            assert!(long.dot(&Vector3::x()) > 1.0 - 1e-5, "{long:?}");
            // The short axes lie along the wall's turned edges.
            let y = r * Vector3::y();
            let c = [frame * Vector3::y(), frame * Vector3::z()]
                .map(|e| y.dot(&e).abs())
                .into_iter()
                .fold(0.0, Real::max);
            assert!(c > 1.0 - 1e-5, "{c}");
            // The leading face is δ in front of the wall.
            let front = p.entry * Point3::new(0.08, 0.0, 0.0);
            assert!((front.x - 0.497).abs() < 1e-5, "{front}");
            // The push goes along −n, four radii deep, without turning.
            let push = p.target.translation.vector - p.entry.translation.vector;
            assert!((push - Vector3::new(0.35, 0.0, 0.0)).norm() < 1e-5);
            assert_eq!(p.target.rotation, p.entry.rotation);
        }
        // The lateral offsets: centred on the held centre, σ 15 mm.
        let (n, ys, zs) = (
            probes.len() as Real,
            probes.iter().map(|p| p.entry.translation.y - 0.01),
            probes.iter().map(|p| p.entry.translation.z + 0.02),
        );
        let (my, mz) = (ys.clone().sum::<Real>() / n, zs.clone().sum::<Real>() / n);
        let sy = (ys.map(|y| (y - my).powi(2)).sum::<Real>() / n).sqrt();
        assert!(my.abs() < 0.002 && mz.abs() < 0.002, "{my} {mz}");
        assert!((sy - LATERAL_SIGMA).abs() < 0.002, "{sy}");
    }

    #[test]
    fn a_push_that_would_leave_the_bounds_stops_at_them() {
        let space = ConfigSpace::new(
            Point3::new(-1.0, -0.15, -0.15),
            Point3::new(1.0, 0.15, 0.15),
            0.0875,
        );
        let at = |x: Real, y: Real| Isometry3::translation(x, y, 0.0);
        // Pushed along (0.85, -0.53, 0): y leaves first, at y = -0.15.
        let p = Probe {
            entry: at(0.6, -0.03),
            target: at(0.6 + 0.85 * 0.35, -0.03 - 0.53 * 0.35),
        };
        let within = p.within(&space);
        assert!(space.contains(&within.target));
        let cut = within.target.translation.vector;
        assert!((cut.y + 0.15).abs() < 1e-5, "{cut:?}");
        let along = (cut.x - 0.6) / 0.85;
        assert!((along - 0.12 / 0.53).abs() < 1e-4, "{cut:?}");
        // Inside the bounds all the way: unchanged.
        let q = Probe {
            entry: at(0.0, 0.0),
            target: at(0.35, 0.0),
        };
        assert_eq!(q.within(&space), q);
    }

    #[test]
    fn the_end_nearest_the_wall_leads_and_a_frame_without_edges_in_the_plane_keeps_the_roll() {
        // The bar nearly upright over a floor, its −x end down.
        let held = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -1.45);
        let q = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.2), held);
        // A frame whose axes all leave the floor's plane by 30° or more.
        let frame = UnitQuaternion::from_axis_angle(
            &Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)),
            std::f32::consts::FRAC_PI_4,
        );
        let w = wall(Vector3::z(), Point3::origin());
        let p = insertion(frame).draw(&q, &w, &mut Rng::new(1));
        let down = p.entry.rotation * Vector3::x();
        assert!(down.dot(&-Vector3::z()).abs() > 1.0 - 1e-5, "{down:?}");
        let low = [0.08, -0.08]
            .map(|x| (p.entry * Point3::new(x, 0.0, 0.0)).z)
            .into_iter()
            .fold(Real::INFINITY, Real::min);
        assert!((low - 0.003).abs() < 1e-5, "{low}");
        // No roll: the smallest turn of the held rotation, about an axis
        // in the floor's plane.
        let turn = p.entry.rotation * held.inverse();
        let axis = turn.axis().map_or(Vector3::y(), |a| a.into_inner());
        assert!(axis.dot(&Vector3::z()).abs() < 1e-3, "{axis:?}");
        // A mesh wall (no frame) keeps the operator's roll too.
        let mesh = Insertion {
            frames: vec![None],
            ..insertion(frame)
        };
        let m = mesh.draw(&q, &w, &mut Rng::new(1));
        assert!(m.entry.rotation.angle_to(&p.entry.rotation) < 1e-5);
    }
}
