//! The contact as HapticSampling reads it (paper, section II-C): the
//! sampling plane through the first contact of an episode, its normal n_c
//! and tangent t_c, the current contact point, f_u and Δp. The operator
//! state builds it ([`super::operator`]); the ellipse and the contact
//! shooters read it. It owns no query of the scene, so that those three can
//! depend on it without depending on each other.

use crate::na::{Point3, Unit, UnitQuaternion, Vector3};
use crate::{Config, Real};

/// Vertices within this distance of the one nearest the plane share the
/// contact (a face lying on the plane touches along its whole area).
pub const CONTACT_POINT_BAND: Real = 0.001;

/// The contact the operator is making, as HapticSampling reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// A point of the sampling plane: the first contact of the episode.
    pub plane_point: Point3<Real>,
    /// n_c: unit normal of the sampling plane, out of the surface (towards
    /// the part).
    pub normal: Unit<Vector3<Real>>,
    /// t_c: unit tangent of the plane, by Gram–Schmidt against a fixed axis.
    pub tangent: Unit<Vector3<Real>>,
    /// The current contact point, on the plane.
    pub point: Point3<Real>,
    /// f_u (newtons); zero when the reading's force was not finite.
    pub force: Vector3<Real>,
    /// Δp: the difference of the two last device positions (metres).
    pub delta_p: Vector3<Real>,
    /// The part's orientation when the episode began (I-RRT-C samples with it).
    pub start_orientation: UnitQuaternion<Real>,
    /// The obstacle touched first.
    pub obstacle: usize,
    /// The height of the part's lowest vertex above the plane when the
    /// episode began (m): a part that reaches below its first contact's
    /// plane from the start (a concave one) has not left it for that.
    pub start_height: Real,
}

/// The middle of the part's vertices nearest to the plane through
/// `plane_point` with normal `normal`, for the part at `q`, projected on the
/// plane; and the height of the nearest vertex above the plane.
pub fn contact_point(
    vertices: &[Point3<Real>],
    q: &Config,
    plane_point: &Point3<Real>,
    normal: &Unit<Vector3<Real>>,
) -> (Point3<Real>, Real) {
    let height = |w: &Point3<Real>| (w - plane_point).dot(normal);
    let low = vertices
        .iter()
        .map(|v| height(&(q * v)))
        .fold(Real::INFINITY, Real::min);
    let (mut sum, mut n) = (Vector3::zeros(), 0.0);
    for v in vertices {
        let w = q * v;
        if height(&w) <= low + CONTACT_POINT_BAND {
            sum += w.coords;
            n += 1.0;
        }
    }
    let c = Point3::from(sum / n);
    (c - normal.into_inner() * height(&c), low)
}

/// t_c: Gram–Schmidt of a fixed axis against n (x, or y when x is nearly
/// parallel to n).
pub fn tangent_of(normal: &Unit<Vector3<Real>>) -> Unit<Vector3<Real>> {
    let axis = if normal.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    Unit::new_normalize(axis - normal.into_inner() * axis.dot(normal))
}
