//! The arm's contact physics, the voxmap-pointshell approach (McNeely,
//! Puterbaugh and Troy, SIGGRAPH 1999): a signed distance field of the
//! obstacles ([`distance_field`]), sampled from the exact distance to their
//! union ([`exact_distance`]), probed by points on the part's surface
//! ([`point_shell`]) for the contacts of a pose ([`shell_contacts`]);
//! [`union_boundary`] gives depths inside piles of overlapping boxes, where
//! the field's sign must come from the union's boundary and not from each
//! box alone.
//!
//! Only the arm uses these: the planner's operator state measures contact
//! with the exact queries of `hrrtc_core::geometry`.

pub mod distance_field;
pub mod exact_distance;
pub mod point_shell;
pub mod shell_contacts;
pub mod union_boundary;

use hrrtc_core::Real;

/// The cell size the arm's field is built with (metres): four cells across
/// the 1 cm plates of the paper's scenes. Here, above the field and the
/// exact distance that both size themselves by it.
pub const DEFAULT_CELL: Real = 0.0025;
