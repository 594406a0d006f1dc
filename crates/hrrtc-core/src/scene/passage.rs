//! Passages: the openings a scene's part goes through on its way from start
//! to goal, in order. They take no part in planning; experiments use them to
//! say where the part was at a given moment (how many openings it had gone
//! through when the planner solved).

use crate::na::{Isometry3, Point3, Vector3};
use crate::Real;

/// One opening, as a box in the scene frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Passage {
    pub name: String,
    /// The opening's frame: origin at its centre, x along the way through
    /// (from the start's side to the goal's).
    pub pose: Isometry3<Real>,
    /// Half the box's edge lengths in that frame; `x` is half its depth.
    pub half_extents: Vector3<Real>,
}

impl Passage {
    /// Whether the part's reference point, moving in a straight line from
    /// `a` to `b`, leaves the opening forward through its exit face (the
    /// face on the goal's side, within the opening's width and height). A
    /// motion that goes around or through the wall beside it does not.
    pub fn exits(&self, a: &Point3<Real>, b: &Point3<Real>) -> bool {
        let (pa, pb) = (
            self.pose.inverse_transform_point(a),
            self.pose.inverse_transform_point(b),
        );
        let h = self.half_extents;
        if !(pa.x <= h.x && pb.x > h.x) {
            return false;
        }
        let t = (h.x - pa.x) / (pb.x - pa.x);
        let at = pa + (pb - pa) * t;
        at.y.abs() <= h.y && at.z.abs() <= h.z
    }

    /// Whether `p` (a part's reference point) lies inside the opening's box.
    pub fn contains(&self, p: &Point3<Real>) -> bool {
        let local = self.pose.inverse_transform_point(p);
        let h = self.half_extents;
        local.x.abs() <= h.x && local.y.abs() <= h.y && local.z.abs() <= h.z
    }
}

/// How far through a scene's passages a moving point has come. Passage `k`
/// counts once the point has left it forward after passages `1..k`, and
/// stays counted: the question asked of a run is whether the part had yet
/// got through, not where it went back to.
#[derive(Clone, Debug)]
pub struct PassageProgress {
    passed: usize,
    last: Point3<Real>,
}

impl PassageProgress {
    pub fn new(start: Point3<Real>) -> PassageProgress {
        PassageProgress {
            passed: 0,
            last: start,
        }
    }

    /// Moves the point to `p`.
    pub fn update(&mut self, passages: &[Passage], p: Point3<Real>) {
        while let Some(next) = passages.get(self.passed) {
            if !next.exits(&self.last, &p) {
                break;
            }
            self.passed += 1;
        }
        self.last = p;
    }

    /// How many passages, in order, the point has gone through.
    pub fn passed(&self) -> usize {
        self.passed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::na::{Translation3, UnitQuaternion};

    /// A 10 mm deep, 60 × 40 mm opening at x = 1, facing +x.
    fn slot() -> Passage {
        Passage {
            name: "slot".into(),
            pose: Isometry3::from_parts(
                Translation3::new(1.0, 0.0, 0.0),
                UnitQuaternion::identity(),
            ),
            half_extents: Vector3::new(0.005, 0.03, 0.02),
        }
    }

    fn p(x: Real, y: Real, z: Real) -> Point3<Real> {
        Point3::new(x, y, z)
    }

    #[test]
    fn leaving_forward_through_the_opening_counts() {
        let s = slot();
        assert!(s.exits(&p(0.9, 0.0, 0.0), &p(1.1, 0.01, -0.01)));
        // Already inside, then out of the exit face.
        assert!(s.exits(&p(1.0, 0.0, 0.0), &p(1.0051, 0.0, 0.0)));
    }

    #[test]
    fn beside_the_opening_backwards_or_short_of_it_does_not() {
        let s = slot();
        // Through the wall 5 mm beside the opening's edge.
        assert!(!s.exits(&p(0.9, 0.035, 0.0), &p(1.1, 0.035, 0.0)));
        assert!(!s.exits(&p(0.9, 0.0, 0.025), &p(1.1, 0.0, 0.025)));
        // Backwards through the opening.
        assert!(!s.exits(&p(1.1, 0.0, 0.0), &p(0.9, 0.0, 0.0)));
        // Into the opening but not out.
        assert!(!s.exits(&p(0.9, 0.0, 0.0), &p(1.004, 0.0, 0.0)));
        // Beyond it all along.
        assert!(!s.exits(&p(1.1, 0.0, 0.0), &p(1.2, 0.0, 0.0)));
    }

    #[test]
    fn the_crossing_point_is_where_the_motion_meets_the_exit_face() {
        // A diagonal motion whose ends are both beside the opening (|y| >
        // 0.03) but which crosses the exit face at y = 0.
        let s = slot();
        assert!(s.exits(&p(0.995, -0.05, 0.0), &p(1.015, 0.05, 0.0)));
    }

    #[test]
    fn a_turned_opening_is_passed_along_its_own_axis() {
        // The slot turned 90° about z: the way through is +y.
        let mut s = slot();
        s.pose.rotation =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (90.0 as Real).to_radians());
        assert!(s.exits(&p(1.0, -0.1, 0.0), &p(1.0, 0.1, 0.0)));
        assert!(!s.exits(&p(0.9, 0.0, 0.0), &p(1.1, 0.0, 0.0)));
    }

    #[test]
    fn progress_counts_passages_in_order_only() {
        let first = slot();
        let second = Passage {
            pose: Isometry3::translation(2.0, 0.0, 0.0),
            ..slot()
        };
        let passages = [first, second];
        let mut progress = PassageProgress::new(p(0.0, 0.0, 0.0));
        // Around the first opening (through its wall), then through the
        // second: the second does not count before the first.
        progress.update(&passages, p(1.5, 0.1, 0.0));
        progress.update(&passages, p(2.5, 0.0, 0.0));
        assert_eq!(progress.passed(), 0);
        // Back, and through both properly; a return leaves the count.
        progress.update(&passages, p(0.5, 0.0, 0.0));
        progress.update(&passages, p(1.5, 0.0, 0.0));
        assert_eq!(progress.passed(), 1);
        progress.update(&passages, p(2.5, 0.0, 0.0));
        assert_eq!(progress.passed(), 2);
        progress.update(&passages, p(0.0, 0.0, 0.0));
        assert_eq!(progress.passed(), 2);
    }

    #[test]
    fn one_long_motion_through_two_openings_counts_both() {
        let passages = [
            slot(),
            Passage {
                pose: Isometry3::translation(2.0, 0.0, 0.0),
                ..slot()
            },
        ];
        let mut progress = PassageProgress::new(p(0.0, 0.0, 0.0));
        progress.update(&passages, p(3.0, 0.0, 0.0));
        assert_eq!(progress.passed(), 2);
    }
}
