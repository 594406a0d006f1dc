//! The part against the field: the shell points of the part (its
//! [`PointShell`]) that come within a threshold of an obstacle at a pose,
//! with their depths and normals: the servo loop's contact query.

use crate::field::distance_field::DistanceField;
use crate::field::point_shell::PointShell;
use hrrtc_core::na::{Point3, Unit, Vector3};
use hrrtc_core::{Config, Real};

/// One shell point closer to an obstacle than the query's threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellContact {
    /// Index of the shell point.
    pub index: usize,
    /// The shell point, scene frame.
    pub point: Point3<Real>,
    /// Unit normal out of the obstacle (the field's gradient), scene frame.
    pub normal: Unit<Vector3<Real>>,
    /// Penetration depth: positive inside the obstacle, negative for a point
    /// still that far from it.
    pub depth: Real,
}

/// The result of probing a field with a point shell at one pose.
#[derive(Clone, Debug, Default)]
pub struct ShellContacts {
    pub contacts: Vec<ShellContact>,
    /// Index into `contacts` of the deepest one.
    pub deepest: Option<usize>,
}

impl ShellContacts {
    /// Whether any shell point came within the threshold.
    pub fn any(&self) -> bool {
        !self.contacts.is_empty()
    }

    pub fn deepest(&self) -> Option<&ShellContact> {
        self.deepest.map(|i| &self.contacts[i])
    }

    /// Whether any shell point is inside an obstacle.
    pub fn penetrating(&self) -> bool {
        self.deepest().is_some_and(|c| c.depth > 0.0)
    }

    /// Recomputes the contacts in place (no allocation once warmed up): this
    /// is the servo loop's query.
    pub fn update(
        &mut self,
        field: &DistanceField,
        shell: &PointShell,
        pose: &Config,
        threshold: Real,
    ) {
        self.contacts.clear();
        self.deepest = None;
        // Whole-shell early out: the field is 1-Lipschitz, and the coarse
        // value is within a brick diagonal of the truth.
        let centre = Point3::from(pose.translation.vector);
        if field.distance(&centre) - shell.radius() - field.brick_diagonal() > threshold {
            return;
        }
        let mut best = Real::INFINITY;
        for (i, local) in shell.points.iter().enumerate() {
            let p = pose * local;
            let Some((d, g)) = field.near_distance_and_gradient(&p, threshold) else {
                continue;
            };
            if d >= threshold {
                continue;
            }
            // A zero gradient (the medial axis of a plate, exactly) gives no
            // direction: fall back to the shell point's own inward normal.
            let normal =
                Unit::try_new(g, 1.0e-6).unwrap_or_else(|| -(pose.rotation * shell.normals[i]));
            if d < best {
                best = d;
                self.deepest = Some(self.contacts.len());
            }
            self.contacts.push(ShellContact {
                index: i,
                point: p,
                normal,
                depth: -d,
            });
        }
    }
}

/// The contacts of `shell` at `pose` against `field`: every shell point whose
/// signed distance is below `threshold` (metres; use 0 for penetrations only).
pub fn shell_contacts(
    field: &DistanceField,
    shell: &PointShell,
    pose: &Config,
    threshold: Real,
) -> ShellContacts {
    let mut c = ShellContacts::default();
    c.update(field, shell, pose, threshold);
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::geometry::collision::boxes;
    use hrrtc_core::geometry::mesh::Mesh;
    use parry3d::bounding_volume::Aabb;

    #[test]
    fn shell_contacts_report_the_deepest_point_and_the_normal() {
        let w = boxes(&[([0.05, 0.3, 0.3], [0.0, 0.0, 0.0])]);
        let region = Aabb::new(Point3::new(-0.2, -0.2, -0.2), Point3::new(0.2, 0.2, 0.2));
        let f = DistanceField::build(&w, region, 0.0025, 0.005).unwrap();
        let shell = PointShell::sample(&Mesh::cuboid([0.1, 0.1, 0.1]), 0.01);
        // The cube's -x face 1 mm into the wall's +x face (x = 0.025).
        let pose = Config::translation(0.025 + 0.05 - 0.001, 0.0, 0.0);
        let c = shell_contacts(&f, &shell, &pose, 0.0);
        assert_eq!(c.contacts.len(), 121);
        let deepest = c.deepest().unwrap();
        assert!((deepest.depth - 0.001).abs() < 1e-4);
        assert!(deepest.normal.x > 0.999);
        assert!(c.penetrating());
        // 2 mm away: nothing within 1 mm, the face within 3 mm.
        let away = Config::translation(0.025 + 0.052, 0.0, 0.0);
        assert!(!shell_contacts(&f, &shell, &away, 0.001).any());
        assert_eq!(shell_contacts(&f, &shell, &away, 0.003).contacts.len(), 121);
        // Far away: the early out.
        assert!(!shell_contacts(&f, &shell, &Config::translation(0.2, 0.0, 0.0), 0.003).any());
    }
}
