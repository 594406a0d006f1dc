//! `feedback`: the daemon's answer to each device state (PROTOCOL.md
//! section 7): the guidance force and torque to add to what the operator
//! feels, the planner's [`Mode`], and, in contact, the [`ContactPlane`] and
//! the H-RRT-C [`Ellipse`] that the planner samples on.

use serde::{Deserialize, Serialize};

use crate::codec::{plain_message, StreamMessage};
use crate::geometry::{Pose, Vec3};
use crate::topic::Topic;
use crate::validate::{self as check, invalid, Invalid, Problem};

/// The daemon's answer to one device state: the force and torque for the
/// device to add to what the operator feels, and what the planner is doing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Feedback {
    /// One more than in the previous feedback.
    pub seq: u64,
    /// When the feedback was computed (s, the daemon's monotonic clock).
    pub t: f64,
    /// The `seq` of the newest device state that the feedback answers.
    pub device_seq: u64,
    /// That device state's `t`, echoed, so the device measures round trips
    /// on its own clock.
    pub device_t: f64,
    /// The guidance force (N) to add to the device's own contact force.
    pub force: Vec3,
    /// The guidance torque (N·m) to add, about the part's origin.
    pub torque: Vec3,
    pub mode: Mode,
    /// The contact plane the planner samples on, whenever `mode` is
    /// [`Mode::Contact`] (either shooter).
    pub plane: Option<ContactPlane>,
    /// The H-RRT-C sampling ellipse on that plane, whenever `mode` is
    /// [`Mode::Contact`] and the shooter is `hrrtc`; the same ellipse the
    /// planner draws in.
    pub ellipse: Option<Ellipse>,
    /// The answered device state's `pose` and `handle`, echoed so that a
    /// viewer draws the part where the planner sees it. Absent from older
    /// daemons' feedback.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<Pose>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub handle: Option<Pose>,
    /// When the daemon read the answered device state (s, the daemon's
    /// clock, as `t`): `t - received_t` is the daemon's own share of the
    /// round trip, the rest is the link's. Absent from older daemons'
    /// feedback.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub received_t: Option<f64>,
}

/// The planner's mode as the operator should see it.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// No scene, or planning not started.
    #[default]
    Idle,
    /// Planning from random samples only (α = 1).
    Random,
    /// Planning from random samples and the operator's configuration, in the
    /// proportion set by α.
    Operator,
    /// The part touches an obstacle and the planner samples contact
    /// configurations on [`Feedback::plane`]: inside [`Feedback::ellipse`]
    /// with the `hrrtc` shooter, anywhere within the bounds with `irrtc`.
    Contact,
    /// A solution exists; the feedback force pulls the part along it.
    Guiding,
    /// Planning is paused.
    Paused,
}

/// The plane the planner samples contact configurations on: through the
/// contact point, with the normal of the surface first touched (paper,
/// section III) and the plane's reference tangent `t_c`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ContactPlane {
    /// The part's current contact point, on the plane (m).
    pub point: Vec3,
    /// `n_c`, unit, out of the obstacle (towards the part).
    pub normal: Vec3,
    /// `t_c`, unit, in the plane: the world x axis made orthogonal to
    /// `normal` (Gram–Schmidt), or the y axis when `|normal.x| ≥ 0.9`.
    pub tangent: Vec3,
}

/// The region where the H-RRT-C planner samples contact configurations: an
/// ellipse on the contact plane, centred at the contact point (paper,
/// section II.C, Algorithm 1 and equations 1–3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Ellipse {
    /// The contact point (m).
    pub center: Vec3,
    /// The contact plane's normal `n_c`, unit, out of the obstacle.
    pub normal: Vec3,
    /// The plane's reference tangent `t_c` (as in [`ContactPlane`]).
    pub tangent: Vec3,
    /// The direction of the major axis, unit, in the contact plane:
    /// `cos θ · tangent + sin θ · (normal × tangent)`.
    pub major_axis: Vec3,
    /// Half the major axis (m), `b_a` scaled to the area.
    pub semi_major: f64,
    /// Half the minor axis (m), `s_a` scaled to the area; ≤ `semi_major`.
    pub semi_minor: f64,
    /// θ (rad, in [-π, π]): the angle from `tangent` to `major_axis`,
    /// positive counter-clockwise about `normal` (right-hand rule).
    pub theta: f64,
    /// φ (rad, in [0, 1]): the angle between the operator's force and the
    /// normal taken towards the surface (equation 1), capped at 1 rad;
    /// `semi_major / semi_minor = exp(4φ)` (equation 2).
    pub phi: f64,
    /// The area π · semi_major · semi_minor (m²), which grows with ‖f_u‖.
    pub area: f64,
}

/// A unit normal and a unit direction perpendicular to it (the fields'
/// names given whole, so that a valid message costs no allocation).
fn normal_and_axis(
    (normal_field, normal): (&str, &Vec3),
    (axis_field, axis): (&str, &Vec3),
) -> Result<(), Invalid> {
    check::unit_vector(normal_field, normal)?;
    check::unit_vector(axis_field, axis)?;
    if check::dot(normal, axis).abs() > check::UNIT_VECTOR_TOLERANCE {
        return Err(invalid(
            axis_field,
            Problem::Inconsistent("not perpendicular to the normal"),
        ));
    }
    Ok(())
}

fn validate_feedback(f: &Feedback) -> Result<(), Invalid> {
    check::non_negative("t", f.t)?;
    check::non_negative("device_t", f.device_t)?;
    check::vector("force", &f.force, check::MAX_FORCE_N)?;
    check::vector("torque", &f.torque, check::MAX_TORQUE_NM)?;
    if let Some(p) = &f.plane {
        check::position("plane.point", &p.point)?;
        normal_and_axis(("plane.normal", &p.normal), ("plane.tangent", &p.tangent))?;
    }
    if let Some(e) = &f.ellipse {
        check::position("ellipse.center", &e.center)?;
        let normal = ("ellipse.normal", &e.normal);
        normal_and_axis(normal, ("ellipse.tangent", &e.tangent))?;
        normal_and_axis(normal, ("ellipse.major_axis", &e.major_axis))?;
        check::in_range(
            "ellipse.semi_major",
            e.semi_major,
            0.0,
            check::MAX_COORDINATE_M,
        )?;
        check::in_range("ellipse.semi_minor", e.semi_minor, 0.0, e.semi_major)?;
        check::in_range(
            "ellipse.theta",
            e.theta,
            -std::f64::consts::PI,
            std::f64::consts::PI,
        )?;
        check::in_range("ellipse.phi", e.phi, 0.0, std::f64::consts::FRAC_PI_2)?;
        check::non_negative("ellipse.area", e.area)?;
    }
    for (field, p) in [("pose", &f.pose), ("handle", &f.handle)] {
        if let Some(p) = p {
            check::pose(field, p)?;
        }
    }
    Ok(())
}

plain_message!(Feedback, "feedback", validate_feedback);

impl StreamMessage for Feedback {
    const TOPIC: Topic = Topic::Feedback;
}
