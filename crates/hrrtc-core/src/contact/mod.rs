//! The paper's own contribution (H-RRT-C, sections II and III), in one
//! folder and in the paper's order:
//!
//! - [`surface`]: the contact as HapticSampling reads it (plane, n_c, t_c,
//!   contact point, f_u, Δp).
//! - [`touched`]: every surface the part touches at once, beside the
//!   paper's one plane (hrrtc's, from the paper's future work).
//! - [`operator`]: the operator state, q_device and the contact, computed
//!   from each device reading.
//! - [`ellipse`]: the sampling ellipse 𝓔, equations 1 ([`phi`]), 2
//!   ([`axis_ratio`]) and 3 ([`theta`]), composed by [`haptic_ellipse`].
//! - [`multi_surface`]: the settling of a contact sample that keeps the
//!   touched set (hrrtc's).
//! - [`shooter`]: the contact shooters, which turn a point of the ellipse
//!   (H-RRT-C) or of the plane (I-RRT-C) into a contact configuration.
//! - [`haptic_sampling`](mod@haptic_sampling): Algorithm 1,
//!   [`haptic_sampling()`], which composes the ellipse and the shooter.
//! - [`insertion`]: insertion probes, the part squared to the wall the
//!   operator presses on and pushed in (hrrtc's, where a person jams at an
//!   opening's mouth).
//! - [`adaptive`]: the spread and α that adapt to the acceptance of recent
//!   draws and to the operator's progress (hrrtc's, from section VI).
//! - [`interactive`]: Algorithm 2, [`InteractivePlanner`], authority sharing
//!   with α on top of BiRRT.
//!
//! Dependencies run down that list: nothing here imports what comes after
//! it, and the planners and geometry it builds on do not import it.

pub mod adaptive;
pub mod ellipse;
pub mod haptic_sampling;
pub mod insertion;
pub mod interactive;
pub mod multi_surface;
pub mod operator;
pub mod shooter;
pub mod surface;
pub mod touched;

pub use adaptive::{AlphaAdapter, SpreadAdapter};
pub use ellipse::{axis_ratio, haptic_ellipse, phi, theta, AreaLaw, Ellipse, EllipseParams};
pub use haptic_sampling::haptic_sampling;
pub use interactive::{
    mode_for, Alpha, ContactShare, Extensions, InteractivePlanner, InteractiveSettings, Mode,
    ParamError, SourceCounter, SourceCounters, GREEDY_NEIGHBORS,
};
pub use operator::{
    ContactDetector, DeviceReading, OperatorState, ReadingError, DEFAULT_CONTACT_THRESHOLD,
};
pub use shooter::{
    face_distance, ContactShooter, Draw, Rejection, ShooterKind, ShooterParams, Shot,
};
pub use surface::{contact_point, tangent_of, Contact, CONTACT_POINT_BAND};
pub use touched::{Surface, Touched, MAX_TOUCHED};
