//! Projection onto the free space: a configuration that penetrates an
//! obstacle, or lies within the planner's clearance of one, moved to a free
//! configuration close by.
//!
//! Why: the operator's device configuration in contact is pressed into a
//! wall (a haptic proxy sinks into it, a real front end's pose does too),
//! and in a narrow passage the part is also tilted against it. Such a
//! configuration is refused by the validator, so the operator's passage
//! never enters the roadmap. Projecting it keeps what the operator showed
//! (where the part is and how it is turned) and drops only the penetration.
//!
//! How: Gauss–Newton on the penetration, as a constraint-based contact
//! solver does. Each contact i (a point p_i of the part, the obstacle's
//! outward normal n_i, and how much closer than the target clearance it is,
//! d_i) asks for a motion with n_i·(Δt + ω × r_i) = d_i, r_i = p_i − the
//! part's reference point. The rows [n_iᵀ, (r_i × n_i)ᵀ / R] (R the part's
//! radius, so that both halves of the unknown are metres, as the metric's)
//! are solved in the damped least-squares sense, the step is applied and
//! the contacts are found again, until the validator accepts the
//! configuration. The lever arms r_i make a part pressed in at one end turn
//! as well as slide; [`ProjectionMode::Translation`] keeps the orientation
//! (the ablation the issue asks for).
//!
//! Contacts come from two queries of the true (not grown) obstacles: the
//! exact closest or deepest pair per obstacle (`CollisionWorld::contacts`),
//! and each vertex of the part against each box obstacle near it (a signed
//! distance, exact for a box), which gives a part lying along a wall one row
//! per end, so its tilt shows.

use crate::geometry::collision::CollisionWorld;
use crate::na::{Matrix6, Point3, UnitQuaternion, Vector3, Vector6};
use crate::space::rotation_angle;
use crate::validation::Validator;
use crate::{Config, Real};
use parry3d::bounding_volume::BoundingVolume;

/// Whether and how a configuration is projected (an ablation switch).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionMode {
    /// Not projected: a colliding configuration is refused.
    Off,
    /// Translated out only, the orientation kept.
    Translation,
    /// Translated and turned out (the default).
    #[default]
    Full,
}

/// A configuration the projection freed, and how far it moved it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projected {
    pub config: Config,
    /// How far the reference point moved (metres).
    pub translation: Real,
    /// How far the part turned (radians).
    pub rotation: Real,
    /// Gauss–Newton steps taken (0: already free).
    pub steps: u32,
}

/// Why a configuration could not be projected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Unprojectable {
    #[error("projection is off")]
    Off,
    #[error("still not free after {0} steps")]
    NotFreed(u32),
    #[error("freeing it would move the part farther than a correction may")]
    TooFar,
    #[error("no contact to push on, yet not free")]
    NoContact,
}

/// Most Gauss–Newton steps: a penetration of a few millimetres is gone in
/// two or three; more means the part is wedged.
pub const MAX_STEPS: u32 = 12;
/// A projection is a correction of the operator's pose, not a new pose: it
/// may move the part by this much at most (metres; radians).
pub const MAX_TRANSLATION: Real = 0.01;
pub const MAX_ROTATION: Real = 10.0 * std::f32::consts::PI / 180.0;
/// At most this many of the part's vertices give rows (a CAD part's
/// thousands would make each step slow; the exact pair query still sees
/// the deepest point).
const MAX_VERTICES: usize = 64;

/// One contact as the solver sees it.
#[derive(Clone, Copy, Debug)]
struct Row {
    point: Point3<Real>,
    normal: Vector3<Real>,
    /// How far the point must move along `normal` (metres).
    deficit: Real,
}

/// The projection onto a world's free space, prepared once per planner.
#[derive(Clone)]
pub struct Projector {
    /// The true obstacles: contacts are measured against them.
    world: CollisionWorld,
    mode: ProjectionMode,
    /// The distance a projected configuration aims to keep (metres): a
    /// little more than the validator's margin, so that it is not left on
    /// the margin's very boundary.
    target: Real,
    radius: Real,
    vertices: Vec<Point3<Real>>,
}

impl Projector {
    /// Projection in `world` (the true obstacles) onto what a validator with
    /// margin `clearance` (δ/2) accepts, for a part of radius `radius`.
    pub fn new(
        world: &CollisionWorld,
        clearance: Real,
        radius: Real,
        mode: ProjectionMode,
    ) -> Self {
        let all = &world.part.vertices;
        let stride = all.len().div_ceil(MAX_VERTICES).max(1);
        Projector {
            world: world.clone(),
            mode,
            target: 1.2 * clearance,
            radius: radius.max(1.0e-6),
            vertices: all.iter().step_by(stride).copied().collect(),
        }
    }

    pub fn mode(&self) -> ProjectionMode {
        self.mode
    }

    /// `q` moved onto the free space of `validator`, or why it cannot be.
    /// A free `q` comes back unchanged (0 steps).
    pub fn project(&self, q: &Config, validator: &Validator) -> Result<Projected, Unprojectable> {
        let mut at = *q;
        for steps in 0..=MAX_STEPS {
            if validator.is_free(&at) {
                return Ok(self.outcome(q, at, steps));
            }
            if self.mode == ProjectionMode::Off {
                return Err(Unprojectable::Off);
            }
            if steps == MAX_STEPS {
                break;
            }
            let rows = self.rows(&at);
            if rows.is_empty() {
                return Err(Unprojectable::NoContact);
            }
            at = self.apply(&at, &rows);
            let moved = self.outcome(q, at, steps);
            if moved.translation > MAX_TRANSLATION || moved.rotation > MAX_ROTATION {
                return Err(Unprojectable::TooFar);
            }
        }
        Err(Unprojectable::NotFreed(MAX_STEPS))
    }

    fn outcome(&self, from: &Config, to: Config, steps: u32) -> Projected {
        Projected {
            config: to,
            translation: (to.translation.vector - from.translation.vector).norm(),
            rotation: rotation_angle(&from.rotation, &to.rotation),
            steps,
        }
    }

    /// Every contact closer than the target: the exact pair per obstacle,
    /// and the part's vertices against the boxes.
    fn rows(&self, q: &Config) -> Vec<Row> {
        let mut rows: Vec<Row> = self
            .world
            .contacts(q, self.target)
            .into_iter()
            .map(|c| Row {
                point: c.point_on_part,
                normal: c.normal.into_inner(),
                deficit: self.target - c.distance,
            })
            .filter(|r| r.deficit > 0.0)
            .collect();
        let aabb = self.world.part.shape.compute_aabb(q).loosened(self.target);
        for i in self.world.obstacles_near(&aabb) {
            let o = &self.world.obstacles[i];
            let Some(cuboid) = o.solid.shape.as_cuboid() else {
                continue;
            };
            for v in &self.vertices {
                let p = q * v;
                let (distance, normal) = box_signed_distance(&cuboid.half_extents, &o.pose, &p);
                if distance < self.target {
                    rows.push(Row {
                        point: p,
                        normal,
                        deficit: self.target - distance,
                    });
                }
            }
        }
        rows
    }

    /// One damped Gauss–Newton step on `rows`, no longer than the target
    /// clearance's worth of a few millimetres.
    fn apply(&self, q: &Config, rows: &[Row]) -> Config {
        let centre = q.translation.vector;
        let mut jtj = Matrix6::<Real>::zeros();
        let mut jtd = Vector6::<Real>::zeros();
        for r in rows {
            let lever = r.point.coords - centre;
            let turn = if self.mode == ProjectionMode::Full {
                lever.cross(&r.normal) / self.radius
            } else {
                Vector3::zeros()
            };
            let j = Vector6::new(r.normal.x, r.normal.y, r.normal.z, turn.x, turn.y, turn.z);
            jtj += j * j.transpose();
            jtd += j * r.deficit;
        }
        // Damping: a small multiple of the largest diagonal term keeps the
        // solve defined with fewer than six independent rows (the
        // minimum-norm motion) and in translation-only mode.
        let damping = 1.0e-3 * jtj.diagonal().max().max(1.0e-9);
        let x = (jtj + Matrix6::identity() * damping)
            .cholesky()
            .map_or(Vector6::zeros(), |c| c.solve(&jtd));
        let mut dt = Vector3::new(x[0], x[1], x[2]);
        let mut dw = Vector3::new(x[3], x[4], x[5]) / self.radius;
        // One step moves no point by more than a few target clearances, so
        // that the linearisation holds; the loop takes the rest.
        let reach = dt.norm() + dw.norm() * self.radius;
        let limit = 4.0 * self.target;
        if reach > limit {
            dt *= limit / reach;
            dw *= limit / reach;
        }
        Config::from_parts(
            (centre + dt).into(),
            UnitQuaternion::from_scaled_axis(dw) * q.rotation,
        )
    }
}

/// The signed distance from `p` to a box of half extents `h` at `pose`
/// (negative inside), and the box's outward normal at the closest point of
/// its surface, scene frame.
fn box_signed_distance(
    h: &Vector3<Real>,
    pose: &Config,
    p: &Point3<Real>,
) -> (Real, Vector3<Real>) {
    let local = pose.inverse_transform_point(p).coords;
    let excess = local.abs() - h;
    let sign = |i: usize| if local[i] >= 0.0 { 1.0 } else { -1.0 };
    let (distance, normal) = if excess.iter().all(|&e| e <= 0.0) {
        // Inside: out through the nearest face.
        let i = excess.imax();
        let mut n = Vector3::zeros();
        n[i] = sign(i);
        (excess[i], n)
    } else {
        let outside = excess.map(|e| e.max(0.0));
        let d = outside.norm();
        let n = Vector3::from_fn(|i, _| sign(i) * outside[i] / d);
        (d, n)
    };
    (distance, pose.rotation * normal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::collision::boxes;
    use crate::na::Isometry3;
    use crate::space::ConfigSpace;

    /// The validator of `world` for the 0.1 m cube (radius 0.0866 m) in a
    /// 2 m box, δ = 3 mm: a margin of 1.5 mm.
    fn validator(world: &CollisionWorld) -> Validator {
        let space = ConfigSpace::new(
            Point3::new(-1.0, -1.0, -1.0),
            Point3::new(1.0, 1.0, 1.0),
            0.0866,
        );
        Validator::new(world, space, 0.003)
    }

    /// A slot 10 mm wider than the 0.1 m cube (5 mm a side) between two
    /// walls, along x; δ = 3 mm, so the validator's margin is 1.5 mm.
    fn slot() -> (CollisionWorld, Validator) {
        let world = boxes(&[
            ([1.0, 0.2, 0.4], [0.0, 0.155, 0.0]),
            ([1.0, 0.2, 0.4], [0.0, -0.155, 0.0]),
        ]);
        let validator = validator(&world);
        (world, validator)
    }

    fn tilted(yaw_degrees: Real, y: Real) -> Config {
        Isometry3::from_parts(
            Vector3::new(0.0, y, 0.0).into(),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_degrees.to_radians()),
        )
    }

    #[test]
    fn a_tilted_part_pressed_into_a_slot_wall_is_freed_within_the_clearance() {
        let (world, validator) = slot();
        // Turned 4° and pushed 2 mm towards one wall: both far corners
        // are inside the walls.
        let q = tilted(6.0, 0.002);
        assert!(!validator.is_free(&q));
        assert!(!world.is_free(&q), "the true walls are penetrated too");
        let p = Projector::new(&world, 0.0015, 0.0866, ProjectionMode::Full)
            .project(&q, &validator)
            .expect("the slot leaves room for the cube square to it");
        assert!(validator.is_free(&p.config));
        let clearance = world.distance(&p.config, 1.0).map_or(1.0, |(_, d)| d);
        assert!(clearance >= 0.0015, "clearance {clearance}");
        assert!(
            p.rotation > 1.0_f32.to_radians(),
            "it turned, by {} rad",
            p.rotation
        );
        assert!(p.translation <= MAX_TRANSLATION && p.rotation <= MAX_ROTATION);
    }

    #[test]
    fn translation_alone_cannot_free_a_part_turned_across_the_slot() {
        let (world, validator) = slot();
        let q = tilted(6.0, 0.0);
        let only = Projector::new(&world, 0.0015, 0.0866, ProjectionMode::Translation);
        assert!(only.project(&q, &validator).is_err());
        let full = Projector::new(&world, 0.0015, 0.0866, ProjectionMode::Full);
        assert!(full.project(&q, &validator).is_ok());
    }

    #[test]
    fn a_part_sunk_into_a_floor_is_lifted_out() {
        let world = boxes(&[([1.0, 1.0, 0.2], [0.0, 0.0, -0.15])]);
        let validator = validator(&world);
        // The cube's bottom face 2 mm below the floor's top (z = −0.05).
        let q = Isometry3::translation(0.0, 0.0, -0.002);
        let p = Projector::new(&world, 0.0015, 0.0866, ProjectionMode::Translation)
            .project(&q, &validator)
            .unwrap();
        let lift = p.config.translation.vector.z - q.translation.vector.z;
        assert!((0.0035..0.006).contains(&lift), "lifted by {lift} m");
        assert_eq!(p.rotation, 0.0);
    }

    #[test]
    fn a_part_that_does_not_fit_is_refused() {
        // The slot is 2 mm narrower than the cube.
        let world = boxes(&[
            ([1.0, 0.2, 0.4], [0.0, 0.149, 0.0]),
            ([1.0, 0.2, 0.4], [0.0, -0.149, 0.0]),
        ]);
        let validator = validator(&world);
        let r = Projector::new(&world, 0.0015, 0.0866, ProjectionMode::Full)
            .project(&Isometry3::identity(), &validator);
        assert!(r.is_err(), "{r:?}");
    }

    #[test]
    fn a_free_configuration_comes_back_unchanged() {
        let (world, validator) = slot();
        let q = tilted(0.0, 0.0);
        let p = Projector::new(&world, 0.0015, 0.0866, ProjectionMode::Off)
            .project(&q, &validator)
            .unwrap();
        assert_eq!((p.config, p.steps), (q, 0));
    }

    #[test]
    fn the_signed_distance_to_a_box_is_negative_inside() {
        let h = Vector3::new(0.1, 0.1, 0.1);
        let pose = Isometry3::translation(1.0, 0.0, 0.0);
        let (d, n) = box_signed_distance(&h, &pose, &Point3::new(1.08, 0.0, 0.0));
        assert!((d + 0.02).abs() < 1e-6 && (n - Vector3::x()).norm() < 1e-6);
        let (d, _) = box_signed_distance(&h, &pose, &Point3::new(1.13, 0.14, 0.0));
        assert!((d - 0.05).abs() < 1e-6);
    }
}
