//! The pose the arm reports in contact: the proxy moved out of the surface.
//!
//! The proxy is a spring-damper body: to push back on the hand it must sink
//! into what it touches (up to `ContactParams::max_depth`, 2 mm). A planner
//! given that pose gets a configuration inside an obstacle (issue 22: in
//! contact, 98.5 % of the person's reported poses were). So the arm
//! reports a god-object pose instead: the proxy moved out along the
//! contact normals until every shell point lies [`SURFACE_GAP`] outside
//! the surface, while the force the hand feels still comes from the
//! proxy's own depth, so the stiffness it feels is unchanged.
//!
//! The correction is a few linearised Gauss–Newton passes on the shell
//! contacts the tick already found (no new field query, so the 1 kHz tick
//! stays cheap): each contact i with depth d_i (positive inside), normal
//! n_i and lever arm r_i asks that n_i·Δt + (r_i × n_i)·ω ≥ d_i + gap;
//! the rows still short of it are solved in the least-squares sense, the
//! predicted depths updated, and the active set taken again.

use crate::field::shell_contacts::ShellContact;
use hrrtc_core::na::{Matrix6, UnitQuaternion, Vector3, Vector6};
use hrrtc_core::{Config, Real};

/// Reported poses keep this gap to the surface (metres): 20 µm, well under
/// the 0.1 mm of penetration issue 22 allows, so the field's rounding
/// near a surface does not put a reported point back inside.
pub const SURFACE_GAP: Real = 2.0e-5;

/// Linearised passes: the active set settles in two on a face, the others
/// take the rows a rotation brings in.
const PASSES: usize = 4;

/// `pose` (the proxy's, with `contacts` found at it) moved out of the
/// surfaces it penetrates; the part's radius `radius` scales its rotation.
/// A pose with no contact closer than the gap comes back as it is.
pub fn out_of_surface(pose: &Config, contacts: &[ShellContact], radius: Real) -> Config {
    let radius = radius.max(1.0e-3);
    let centre = pose.translation.vector;
    let row = |c: &ShellContact| {
        let n = c.normal.into_inner();
        let t = (c.point.coords - centre).cross(&n) / radius;
        Vector6::new(n.x, n.y, n.z, t.x, t.y, t.z)
    };
    let mut x = Vector6::<Real>::zeros();
    for _ in 0..PASSES {
        let mut jtj = Matrix6::<Real>::zeros();
        let mut jtr = Vector6::<Real>::zeros();
        let mut active = false;
        for c in contacts {
            let j = row(c);
            let short = c.depth - j.dot(&x) + SURFACE_GAP;
            if short > 0.0 {
                jtj += j * j.transpose();
                jtr += j * short;
                active = true;
            }
        }
        if !active {
            break;
        }
        let damping = 1.0e-6 * jtj.diagonal().max().max(1.0e-12);
        match (jtj + Matrix6::identity() * damping).cholesky() {
            Some(c) => x += c.solve(&jtr),
            None => break,
        }
    }
    if x == Vector6::zeros() {
        return *pose;
    }
    // No point needs to move farther than the deepest one is in: a part
    // wedged between two walls, which no motion frees, is moved no more
    // than that (the least-squares motion of opposed rows can be large).
    let deepest = contacts.iter().map(|c| c.depth).fold(0.0, Real::max);
    let allowed = 1.5 * (deepest + SURFACE_GAP);
    let reach = Vector3::new(x[0], x[1], x[2]).norm() + Vector3::new(x[3], x[4], x[5]).norm();
    if reach > allowed {
        x *= allowed / reach;
    }
    let turn = Vector3::new(x[3], x[4], x[5]) / radius;
    Config::from_parts(
        (centre + Vector3::new(x[0], x[1], x[2])).into(),
        UnitQuaternion::from_scaled_axis(turn) * pose.rotation,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::na::{Point3, Unit};

    fn contact(point: [Real; 3], normal: [Real; 3], depth: Real) -> ShellContact {
        ShellContact {
            index: 0,
            point: Point3::from(point),
            normal: Unit::new_normalize(Vector3::from(normal)),
            depth,
        }
    }

    #[test]
    fn a_flat_press_is_lifted_by_its_depth_and_the_gap() {
        let pose = Config::identity();
        let contacts: Vec<_> = [[-0.05, -0.05], [0.05, -0.05], [-0.05, 0.05], [0.05, 0.05]]
            .iter()
            .map(|&[x, y]| contact([x, y, -0.05], [0.0, 0.0, 1.0], 0.001))
            .collect();
        let out = out_of_surface(&pose, &contacts, 0.0866);
        let lift = out.translation.vector.z;
        assert!((lift - 0.001 - SURFACE_GAP).abs() < 1.0e-6, "{lift}");
        assert!(out.rotation.angle() < 1.0e-5);
    }

    #[test]
    fn a_part_sunk_at_one_end_turns_out_as_well_as_lifting() {
        let pose = Config::identity();
        // One end 1 mm in, the other just touching.
        let contacts = [
            contact([0.08, 0.0, -0.02], [0.0, 0.0, 1.0], 0.001),
            contact([-0.08, 0.0, -0.02], [0.0, 0.0, 1.0], 0.0),
        ];
        let out = out_of_surface(&pose, &contacts, 0.0866);
        assert!(out.rotation.angle() > 1.0e-3, "it turned");
        for c in &contacts {
            let moved = out * pose.inverse_transform_point(&c.point);
            let new_depth = c.depth - (moved - c.point).dot(&c.normal);
            assert!(new_depth <= -SURFACE_GAP * 0.5, "{new_depth}");
        }
    }

    #[test]
    fn a_pose_clear_of_the_surface_is_unchanged() {
        let pose = Config::translation(0.1, 0.2, 0.3);
        let contacts = [contact([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], -0.0003)];
        assert_eq!(out_of_surface(&pose, &contacts, 0.05), pose);
    }
}
