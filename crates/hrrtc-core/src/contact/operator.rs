//! The operator's state: what the planner knows of the person at the device.
//!
//! A pure function turns each device reading (the pose of the part the
//! operator holds, q_device, and the force f_u the operator applies) plus the
//! scene into an [`OperatorState`]: q_device, and while the part touches a
//! surface, the contact the paper's HapticSampling reads (section II-C): the
//! contact point, the normal n_c, the tangent t_c, f_u and Δp. The daemon's
//! OperatorThread and the benchmark harness both call [`OperatorState::update`].
//!
//! Contact mode starts when the part touches a surface: it collides, or it
//! comes closer than a small threshold to an obstacle, box or mesh (I-RRT-C
//! entered contact on such a threshold, since an operator without force
//! feedback rarely lands exactly on a surface). It ends as soon as neither
//! holds. The normal n_c is the touched face's, not the direction between
//! two closest points, which rounding turns at micrometre gaps (see
//! `CollisionWorld::contacts`).
//!
//! The sampling surface is the plane through the first contact of the episode,
//! with the normal at that first contact (paper, section III). The paper
//! keeps it until contact ends and leaves switching to successive surfaces
//! to future work (its operator chose surfaces by hand). hrrtc keeps it
//! while the part stays on that plane, sliding onto a neighbouring face
//! included, and switches once the part has left it: its lowest vertex more
//! than twice the contact threshold higher (lifted off, touching something
//! else) or lower (gone past the face's edge: into a tube through its entry
//! face, say) than when the episode began; the contact then starts afresh
//! on what the part touches now. Without that, a part
//! that entered a tube stays in contact with the tube's front face all the
//! way through, and every contact sample is drawn on that face, outside the
//! tube. [`ContactDetector::keeping_first_plane`] restores the paper's rule.
//! The contact point follows the part: it is the middle of the part's
//! vertices nearest to the plane, projected on it.
//!
//! In contact, the state also carries HapticSampling's ellipse (Algorithm 1,
//! lines 2–6), computed here once per reading: the planner's contact shooter
//! samples that ellipse and the daemon's feedback shows that same ellipse, so
//! the operator never sees a region other than the one the planner draws in.
//! Its θ memory (the last direction of motion, kept while the part does not
//! slide) is the previous state's ellipse, and starts afresh with each
//! contact episode.

use super::ellipse::{haptic_ellipse, Ellipse, EllipseParams};
use super::surface::{contact_point, tangent_of, Contact};
use super::touched::Touched;
use crate::geometry::collision::CollisionWorld;
use crate::na::{Point3, Unit, Vector3};
use crate::{Config, Real};

/// Distance below which the part is in contact with an obstacle (metres).
pub const DEFAULT_CONTACT_THRESHOLD: Real = 0.003;

/// One reading of the device, in the scene frame (SI units).
#[derive(Clone, Copy, Debug)]
pub struct DeviceReading {
    /// q_device: the pose of the part the operator holds.
    pub pose: Config,
    /// f_u: the force the operator applies (newtons).
    pub force: Vector3<Real>,
}

/// Why a reading was not used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ReadingError {
    #[error("the device pose has a NaN or infinite value, or a non-unit quaternion")]
    BadPose,
}

/// What the planner knows of the operator at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatorState {
    pub q_device: Config,
    pub contact: Option<Contact>,
    /// HapticSampling's ellipse for `contact`: present exactly when
    /// `contact` is.
    pub ellipse: Option<Ellipse>,
    /// Every surface the part touches (empty out of contact): the
    /// multi-surface shooter keeps them.
    pub touched: Touched,
}

/// The scene queries the operator state needs, prepared once per scene.
#[derive(Clone)]
pub struct ContactDetector {
    world: CollisionWorld,
    /// Every point within the threshold of an obstacle: "closer than the
    /// threshold" is then one intersection test.
    near: CollisionWorld,
    threshold: Real,
    vertices: Vec<Point3<Real>>,
    follow_surfaces: bool,
}

impl ContactDetector {
    /// For the part of `world` (whose distinct vertices locate its contact
    /// point), in contact within `threshold` of an obstacle.
    pub fn new(world: &CollisionWorld, threshold: Real) -> Self {
        ContactDetector {
            world: world.clone(),
            near: world.within(threshold),
            threshold,
            vertices: world.part.vertices.clone(),
            follow_surfaces: true,
        }
    }

    /// The paper's rule: an episode keeps its first plane until contact
    /// ends, whatever the part touches meanwhile.
    pub fn keeping_first_plane(mut self) -> Self {
        self.follow_surfaces = false;
        self
    }

    /// Whether a part whose lowest vertex is `low` above the plane of
    /// `contact` has left it (see the module documentation).
    fn left_plane(&self, contact: &Contact, low: Real) -> bool {
        self.follow_surfaces && (low - contact.start_height).abs() > 2.0 * self.threshold
    }

    /// The part's distinct vertices, in its own frame.
    pub fn vertices(&self) -> &[Point3<Real>] {
        &self.vertices
    }

    pub fn threshold(&self) -> Real {
        self.threshold
    }

    /// The obstacle the part at `q` touches (collides with, or is closer
    /// than the threshold to), if any.
    pub fn touching(&self, q: &Config) -> Option<usize> {
        self.near.first_collision(q)
    }

    /// The first contact of an episode: the closest point on the touched
    /// obstacle and the surface's normal there, stable on edges and ridges
    /// (`CollisionWorld::surface_normal`), from the exact contact query
    /// (once per episode, so its cost does not matter).
    fn first_contact(
        &self,
        q: &Config,
        obstacle: usize,
    ) -> Option<(Point3<Real>, Unit<Vector3<Real>>)> {
        self.world
            .contacts(q, 2.0 * self.threshold)
            .into_iter()
            .filter(|c| c.obstacle == obstacle || c.distance <= 0.0)
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
            .map(|c| (c.point_on_obstacle, self.world.surface_normal(q, &c)))
    }
}

fn finite(v: &Vector3<Real>) -> bool {
    v.iter().all(|c| c.is_finite())
}

impl OperatorState {
    /// The state after `reading`, given the previous one; `sampling` shapes
    /// the ellipse of a contact.
    ///
    /// Defined behaviour on bad input: a pose with a NaN, an infinity or a
    /// non-unit quaternion is refused (`ReadingError::BadPose`; the caller
    /// keeps its previous state); a non-finite force counts as zero force.
    pub fn update(
        previous: Option<&OperatorState>,
        reading: &DeviceReading,
        detector: &ContactDetector,
        sampling: &EllipseParams,
    ) -> Result<OperatorState, ReadingError> {
        let q = reading.pose;
        let r = q.rotation.coords;
        if !finite(&q.translation.vector)
            || !r.iter().all(|c| c.is_finite())
            || (r.norm() - 1.0).abs() > 1e-3
        {
            return Err(ReadingError::BadPose);
        }
        let force = if finite(&reading.force) {
            reading.force
        } else {
            Vector3::zeros()
        };
        let delta_p = previous.map_or(Vector3::zeros(), |p| {
            q.translation.vector - p.q_device.translation.vector
        });

        let contact = detector.touching(&q).and_then(|obstacle| {
            // The ongoing episode's plane, with the part's contact point on
            // it, unless the part has left that plane.
            let ongoing = previous.and_then(|p| p.contact).and_then(|c| {
                let (point, low) = contact_point(&detector.vertices, &q, &c.plane_point, &c.normal);
                (!detector.left_plane(&c, low)).then_some((c, point))
            });
            let (plane_point, normal, start_orientation, obstacle, start_height, point) =
                match ongoing {
                    Some((c, point)) => (
                        c.plane_point,
                        c.normal,
                        c.start_orientation,
                        c.obstacle,
                        c.start_height,
                        point,
                    ),
                    None => {
                        let (p, n) = detector.first_contact(&q, obstacle)?;
                        let (point, low) = contact_point(&detector.vertices, &q, &p, &n);
                        (p, n, q.rotation, obstacle, low, point)
                    }
                };
            Some(Contact {
                plane_point,
                normal,
                tangent: tangent_of(&normal),
                point,
                force,
                delta_p,
                start_orientation,
                obstacle,
                start_height,
            })
        });
        let ellipse = contact.map(|c| {
            // θ carries over only within one episode on one plane.
            let last_theta = previous
                .and_then(|p| p.contact.zip(p.ellipse))
                .filter(|(pc, _)| pc.plane_point == c.plane_point && pc.normal == c.normal)
                .map_or(0.0, |(_, e)| e.theta);
            haptic_ellipse(&c, sampling, last_theta)
        });
        let touched = if contact.is_some() {
            Touched::of(&detector.world, &q, detector.threshold)
        } else {
            Touched::EMPTY
        };
        Ok(OperatorState {
            q_device: q,
            contact,
            ellipse,
            touched,
        })
    }
}
