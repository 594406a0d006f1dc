//! ContactShooter: turns a point of the contact plane into a contact
//! configuration of the part, for H-RRT-C (points in HapticSampling's
//! ellipse, the one the operator state carries, variable orientation) and
//! for I-RRT-C, kept as the baseline (points over the whole plane within the
//! workspace bounds, orientation fixed at the one the part had when contact
//! began).
//!
//! Settling: the part is turned to the sample's orientation and translated so
//! that its contact point (the middle of its vertices nearest the plane) sits
//! on the sampled point, lifted along n_c to the middle of the contact band.
//! The contact band is the set of configurations that the planner's validator
//! accepts (so at least δ/2 from every obstacle, see `validation`) and that
//! rest on the contact face: some lowest vertex of the part has, within
//! δ/2 + `tolerance` straight below it along −n_c, a face whose normal is
//! within about 25° of n_c. Being within that distance of any obstacle is
//! not enough: a part pushed past the face's edge would be "in contact"
//! because a wall beside it is near. A sample outside the band (the real
//! surface is not exactly the plane, or another obstacle is near) is pushed
//! along n_c by bisection, out if it penetrates, in if it floats, until it is
//! in the band; one that cannot be is rejected, counted by reason.
//!
//! With the multi-surface settling ([`ContactShooter::with_multi_surface`],
//! hrrtc's, issue 23) an H-RRT-C sample keeps every surface the part
//! touches instead ([`super::multi_surface`]), and every draw may be
//! narrowed by the adaptive spread's scale ([`Draw::scale`]).

use parry3d::bounding_volume::Aabb;
use parry3d::query::Ray;

use super::ellipse::Ellipse;
use super::multi_surface::{MultiSurface, Unsettled};
use super::surface::{contact_point, tangent_of, Contact, CONTACT_POINT_BAND};
use super::touched::Touched;
use crate::geometry::collision::CollisionWorld;
use crate::na::{Point3, Translation3, Unit, UnitQuaternion, Vector3};
use crate::rng::Rng;
use crate::validation::Validator;
use crate::{Config, Real};

/// A contact belongs to the contact face when its normal is within about
/// 25° of n_c (cosine).
const FACE_ALIGNMENT: Real = 0.9;

/// Width of the contact band beyond the validator's δ/2 margin (metres).
pub const DEFAULT_CONTACT_TOLERANCE: Real = 0.002;

/// Which contact sampling the interactive planner uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShooterKind {
    /// H-RRT-C: HapticSampling's ellipse, variable orientation.
    Hrrtc,
    /// I-RRT-C: the whole plane within the bounds, fixed orientation.
    Irrtc,
    /// No contact sampling: contact is ignored and the planner stays in its
    /// free-space modes.
    None,
}

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShooterParams {
    /// Standard deviation of the random rotation about n_c added to the
    /// device orientation (rad). Default 0.2 (11°).
    pub yaw_spread: Real,
    /// Standard deviation of the tilt about an in-plane axis (rad).
    /// Default 0.05 (3°).
    pub tilt_spread: Real,
    /// Width of the contact band beyond δ/2 (metres).
    pub tolerance: Real,
    /// H-RRT-C with the I-RRT-C orientation rule (fixed at contact start),
    /// for the ablation study.
    pub fixed_orientation: bool,
}

impl Default for ShooterParams {
    fn default() -> Self {
        ShooterParams {
            yaw_spread: 0.2,
            tilt_spread: 0.05,
            tolerance: DEFAULT_CONTACT_TOLERANCE,
            fixed_orientation: false,
        }
    }
}

/// Why a contact sample was not accepted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    /// The part's reference point would leave the workspace bounds.
    OutOfBounds,
    /// Still colliding when pushed out by the whole band.
    Penetrating,
    /// No obstacle within the band even when pushed in (the point is off the
    /// surface's edge, in the air).
    Floating,
    /// I-RRT-C found no point of the plane inside the bounds, or H-RRT-C
    /// was given no ellipse.
    NoPoint,
}

/// One draw of the contact shooter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shot {
    /// The point drawn on the plane.
    pub point: Point3<Real>,
    pub outcome: Result<Config, Rejection>,
}

/// What one contact draw is made from.
#[derive(Clone, Copy, Debug)]
pub struct Draw<'a> {
    pub contact: &'a Contact,
    /// HapticSampling's ellipse (H-RRT-C draws nothing without one).
    pub ellipse: Option<&'a Ellipse>,
    /// Every surface the part touches.
    pub touched: &'a Touched,
    /// The spread's scale ([`super::adaptive::SpreadAdapter`]), in (0, 1].
    pub scale: Real,
}

/// The contact shooter of one scene and planner.
#[derive(Clone)]
pub struct ContactShooter {
    pub kind: ShooterKind,
    pub params: ShooterParams,
    /// The part's vertices (its frame), to find its contact point.
    vertices: Vec<Point3<Real>>,
    /// Obstacles grown to δ/2 + tolerance, rounded: the band's outer edge.
    band: CollisionWorld,
    /// The obstacles as they are, to look for the face under the part.
    world: CollisionWorld,
    margin: Real,
    /// The multi-surface settling, when on ([`Self::with_multi_surface`]).
    multi: Option<MultiSurface>,
}

impl ContactShooter {
    /// The shooter for the part and obstacles of `world`, whose samples
    /// `validator` (built on the same world) accepts.
    pub fn new(
        kind: ShooterKind,
        params: ShooterParams,
        world: &CollisionWorld,
        validator: &Validator,
    ) -> Self {
        let margin = validator.resolution / 2.0;
        ContactShooter {
            kind,
            params,
            vertices: world.part.vertices.clone(),
            band: world.within(margin + params.tolerance),
            world: world.clone(),
            margin,
            multi: None,
        }
    }

    /// The same shooter settling H-RRT-C's samples against every touched
    /// surface ([`super::multi_surface`]), for a part of radius `radius`.
    pub fn with_multi_surface(mut self, radius: Real) -> Self {
        self.multi = Some(MultiSurface::new(
            &self.world,
            self.margin,
            self.params.tolerance,
            radius,
        ));
        self
    }

    /// Draws one contact configuration (Algorithm 1, line 7, called from
    /// [`super::haptic_sampling`]): for H-RRT-C a
    /// point of `ellipse`, HapticSampling's ellipse for `contact` (without
    /// one, nothing is drawn: `Rejection::NoPoint`).
    pub fn shoot(
        &self,
        contact: &Contact,
        ellipse: Option<&Ellipse>,
        q_device: &Config,
        validator: &Validator,
        rng: &mut Rng,
    ) -> Shot {
        let draw = Draw {
            contact,
            ellipse,
            touched: &Touched::EMPTY,
            scale: 1.0,
        };
        self.shoot_in(&draw, q_device, validator, rng)
    }

    /// [`Self::shoot`] for a whole draw: the touched set (kept by the
    /// multi-surface settling) and the spread's scale (the ellipse's axes
    /// and the orientation spread times `scale`, 1 for the paper's).
    pub fn shoot_in(
        &self,
        draw: &Draw,
        q_device: &Config,
        validator: &Validator,
        rng: &mut Rng,
    ) -> Shot {
        let contact = draw.contact;
        match self.kind {
            ShooterKind::Hrrtc => self.shoot_hrrtc(draw, q_device, validator, rng),
            ShooterKind::Irrtc => match plane_point(contact, validator, rng) {
                Some(point) => Shot {
                    point,
                    outcome: self.settle(&point, contact.start_orientation, contact, validator),
                },
                None => Shot {
                    point: contact.point,
                    outcome: Err(Rejection::NoPoint),
                },
            },
            ShooterKind::None => Shot {
                point: contact.point,
                outcome: Err(Rejection::NoPoint),
            },
        }
    }

    /// H-RRT-C's draw: a point of the (scaled) ellipse, the device
    /// orientation varied, settled on the plane or, multi-surface, against
    /// every touched surface (the point's motion in the plane first stripped
    /// of what the other touched walls constrain).
    fn shoot_hrrtc(
        &self,
        draw: &Draw,
        q_device: &Config,
        validator: &Validator,
        rng: &mut Rng,
    ) -> Shot {
        let contact = draw.contact;
        let Some(ellipse) = draw.ellipse.map(|e| e.scaled(draw.scale)) else {
            return Shot {
                point: contact.point,
                outcome: Err(Rejection::NoPoint),
            };
        };
        let mut point = ellipse.sample(rng);
        if self.multi.is_some() {
            let d = draw
                .touched
                .free_part(&(point - contact.point), &contact.normal);
            point = contact.point + d;
        }
        let orientation = if self.params.fixed_orientation {
            contact.start_orientation
        } else {
            self.vary(&q_device.rotation, &contact.normal, draw.scale, rng)
        };
        let outcome = match &self.multi {
            Some(m) => {
                let at = self.placement(&point, orientation, contact);
                let lift = self.margin + self.params.tolerance / 2.0;
                m.settle(at(lift), &contact.normal, draw.touched, validator)
                    .map_err(|u| match u {
                        Unsettled::OutOfBounds => Rejection::OutOfBounds,
                        Unsettled::Penetrating => Rejection::Penetrating,
                        Unsettled::Floating => Rejection::Floating,
                    })
            }
            None => self.settle(&point, orientation, contact, validator),
        };
        Shot { point, outcome }
    }

    /// The device orientation turned by a random yaw about n and a smaller
    /// random tilt about an in-plane axis, both spreads times `scale`.
    fn vary(
        &self,
        base: &UnitQuaternion<Real>,
        n: &Unit<Vector3<Real>>,
        scale: Real,
        rng: &mut Rng,
    ) -> UnitQuaternion<Real> {
        let yaw = UnitQuaternion::from_axis_angle(n, scale * self.params.yaw_spread * rng.normal());
        let t = tangent_of(n);
        let a = (2.0 * std::f64::consts::PI * rng.uniform()) as Real;
        let axis = Unit::new_normalize(t.into_inner() * a.cos() + n.cross(&t) * a.sin());
        let tilt =
            UnitQuaternion::from_axis_angle(&axis, scale * self.params.tilt_spread * rng.normal());
        tilt * yaw * base
    }

    /// The part turned to `orientation` and translated so that its contact
    /// point is on `point`, as a function of the lift of its nearest vertex
    /// above the plane.
    fn placement(
        &self,
        point: &Point3<Real>,
        orientation: UnitQuaternion<Real>,
        contact: &Contact,
    ) -> impl Fn(Real) -> Config {
        let n = contact.normal.into_inner();
        let turned = Config::from_parts(Translation3::identity(), orientation);
        let (c, low) = contact_point(
            &self.vertices,
            &turned,
            &contact.plane_point,
            &contact.normal,
        );
        let anchor = point - c - n * low;
        move |lift| Config::from_parts(Translation3::from(anchor + n * lift), orientation)
    }

    /// Whether some lowest vertex of the part at `q` has a face facing n_c
    /// within the band straight below it.
    fn rests_on_face(&self, q: &Config, contact: &Contact) -> bool {
        let n = contact.normal.into_inner();
        let reach = self.margin + self.params.tolerance;
        let height = |v: &Point3<Real>| (q * v - contact.plane_point).dot(&n);
        let low = self
            .vertices
            .iter()
            .map(height)
            .fold(Real::INFINITY, Real::min);
        self.vertices
            .iter()
            .filter(|v| height(v) <= low + CONTACT_POINT_BAND)
            .any(|v| {
                let from = q * v;
                let ray = Ray::new(from, -n);
                let reach_box = Aabb::from_points([from, from - n * reach]);
                self.world.obstacles_near(&reach_box).any(|i| {
                    let o = &self.world.obstacles[i];
                    o.solid
                        .shape
                        .cast_ray_and_get_normal(&o.pose, &ray, reach, true)
                        .is_some_and(|hit| hit.normal.dot(&n).abs() >= FACE_ALIGNMENT)
                })
            })
    }

    fn settle(
        &self,
        point: &Point3<Real>,
        orientation: UnitQuaternion<Real>,
        contact: &Contact,
        validator: &Validator,
    ) -> Result<Config, Rejection> {
        let tol = self.params.tolerance;
        let at = self.placement(point, orientation, contact);
        let in_band =
            |q: &Config| self.band.first_collision(q).is_some() && self.rests_on_face(q, contact);
        let space = &validator.space;

        let q = at(self.margin + tol / 2.0);
        if !space.contains(&q) {
            return Err(Rejection::OutOfBounds);
        }
        let free = validator.is_free(&q);
        if free && in_band(&q) {
            return Ok(q);
        }
        // Bisection between a lift that collides and one that is free.
        let (mut lo, mut hi) = if free {
            let lo = -tol;
            let q_lo = at(lo);
            if validator.is_free(&q_lo) {
                // Free even below the plane by the band: nothing to rest on
                // unless it is in the band there.
                return if in_band(&q_lo) && space.contains(&q_lo) {
                    Ok(q_lo)
                } else {
                    Err(Rejection::Floating)
                };
            }
            (lo, self.margin + tol / 2.0)
        } else {
            let hi = self.margin + tol;
            if !validator.is_free(&at(hi)) {
                return Err(Rejection::Penetrating);
            }
            (self.margin + tol / 2.0, hi)
        };
        for _ in 0..8 {
            let mid = (lo + hi) / 2.0;
            if validator.is_free(&at(mid)) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let q = at(hi);
        if !space.contains(&q) {
            Err(Rejection::OutOfBounds)
        } else if in_band(&q) {
            Ok(q)
        } else {
            Err(Rejection::Floating)
        }
    }
}

/// The distance from the part at `q` to the contact face of `contact`: to
/// the nearest obstacle whose point nearest to the part is on the contact
/// plane within `slack` and faces the part along n_c (the wall beside a face
/// faces sideways), searching up to `max_distance`.
pub fn face_distance(
    world: &CollisionWorld,
    q: &Config,
    contact: &Contact,
    max_distance: Real,
    slack: Real,
) -> Option<Real> {
    world
        .contacts(q, max_distance)
        .into_iter()
        .filter(|c| {
            let height = (c.point_on_obstacle - contact.plane_point).dot(&contact.normal);
            height.abs() <= slack && c.normal.dot(&contact.normal) >= FACE_ALIGNMENT
        })
        .map(|c| c.distance)
        .min_by(Real::total_cmp)
}

/// I-RRT-C: a point drawn uniformly over the contact plane where it crosses
/// the workspace bounds (rejection sampling in a square of the plane that
/// covers the bounds).
fn plane_point(contact: &Contact, validator: &Validator, rng: &mut Rng) -> Option<Point3<Real>> {
    let space = &validator.space;
    let centre = Point3::from((space.min.coords + space.max.coords) / 2.0);
    let n = contact.normal.into_inner();
    let origin = centre - n * (centre - contact.plane_point).dot(&n);
    let half = space.extent() / 2.0;
    let (t, b) = (contact.tangent.into_inner(), n.cross(&contact.tangent));
    let grown = |p: &Point3<Real>| {
        (0..3).all(|k| p[k] >= space.min[k] - space.radius && p[k] <= space.max[k] + space.radius)
    };
    for _ in 0..64 {
        let p = origin + t * rng.range(-half, half) + b * rng.range(-half, half);
        if grown(&p) {
            return Some(p);
        }
    }
    None
}
