//! A roadmap saved and put back: what a checkpoint needs to continue a run
//! (the daemon's `--resume`), without the indexes that can be rebuilt.
//!
//! Nodes and edges are kept in the order they were made. Put back in that
//! order, each node just before the first edge that needs it, the roadmap
//! gets the same components, with the same ids, as the run that saved it:
//! components merge by size, and a node not yet connected is a component of
//! one that no merge before its first edge can see.

use crate::geometry::collision::CollisionWorld;
use crate::roadmap::{NodeSource, Roadmap};
use crate::space::ConfigSpace;
use crate::{Config, Real};

use super::PlannerBase;

/// A configuration as stored: position [x, y, z] (m), then the unit
/// quaternion [x, y, z, w], in the planner's own precision, so it comes back
/// bit for bit.
pub type StoredConfig = [Real; 7];

/// A roadmap and the counters that go with it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedRoadmap {
    /// Every node in order; the first two are the start and the goal.
    pub nodes: Vec<StoredConfig>,
    /// Every undirected edge in order.
    pub edges: Vec<(u32, u32)>,
    /// Each node's source, in the nodes' order (stored as one letter a
    /// node: a checkpoint of millions of nodes stays small).
    #[serde(with = "source_letters")]
    pub sources: Vec<NodeSource>,
    pub iterations: u64,
    pub collision_checks: u64,
}

/// Node sources as a string of one letter each: `s`tart, `g`oal,
/// `r`andom, `o`perator, `c`ontact (and `x` for a shortcut point, which is
/// no node).
mod source_letters {
    use super::NodeSource;

    const LETTERS: [(NodeSource, char); 6] = [
        (NodeSource::Start, 's'),
        (NodeSource::Goal, 'g'),
        (NodeSource::Random, 'r'),
        (NodeSource::Operator, 'o'),
        (NodeSource::Contact, 'c'),
        (NodeSource::Shortcut, 'x'),
    ];

    pub fn serialize<S: serde::Serializer>(v: &[NodeSource], s: S) -> Result<S::Ok, S::Error> {
        let text: String = v
            .iter()
            .map(|src| {
                LETTERS
                    .iter()
                    .find(|(k, _)| k == src)
                    .map_or('?', |(_, c)| *c)
            })
            .collect();
        s.serialize_str(&text)
    }

    pub fn deserialize<'de, D: serde::Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<NodeSource>, D::Error> {
        let text: String = serde::Deserialize::deserialize(d)?;
        text.chars()
            .map(|c| {
                LETTERS
                    .iter()
                    .find(|(_, l)| *l == c)
                    .map(|(k, _)| *k)
                    .ok_or_else(|| serde::de::Error::custom(format!("{c:?} is no node source")))
            })
            .collect()
    }
}

/// Why a saved roadmap cannot be put back.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RestoreError {
    #[error("the planner already has a roadmap of its own ({0} nodes)")]
    NotFresh(usize),
    #[error("a saved roadmap has the start and the goal first; this one has {0} nodes")]
    TooFew(usize),
    #[error("the saved {which} is not this problem's {which}: it was saved on another scene")]
    OtherProblem { which: &'static str },
    #[error("saved node {0} is not a configuration (not finite, or not a unit quaternion)")]
    BadNode(usize),
    #[error(
        "saved edge {index} ({a}, {b}) does not join two distinct saved nodes, or repeats one"
    )]
    BadEdge { index: usize, a: u32, b: u32 },
    #[error("{sources} node sources saved for {nodes} nodes")]
    Sources { sources: usize, nodes: usize },
    #[error("saved node {0} is not a free configuration of this scene (it collides, or is outside the bounds)")]
    NodeNotFree(usize),
    #[error("saved edge {index} ({a}, {b}) is not a free motion in this scene")]
    EdgeNotFree { index: usize, a: u32, b: u32 },
    #[error("the saved path {0}")]
    Path(&'static str),
}

/// A configuration as a checkpoint stores it.
pub fn saved_config(q: &Config) -> StoredConfig {
    let t = q.translation.vector;
    let r = q.rotation.coords;
    [t.x, t.y, t.z, r.x, r.y, r.z, r.w]
}

/// The configuration stored as `s`, when it is one (finite, a unit
/// quaternion within 1e-3).
pub fn config_of_saved(s: &StoredConfig) -> Option<Config> {
    use crate::na;
    if s.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let q = na::Quaternion::new(s[6], s[3], s[4], s[5]);
    if (q.norm() - 1.0).abs() > 1e-3 {
        return None;
    }
    Some(Config::from_parts(
        na::Translation3::new(s[0], s[1], s[2]),
        na::UnitQuaternion::new_unchecked(q),
    ))
}

impl SavedRoadmap {
    pub fn of(base: &PlannerBase) -> SavedRoadmap {
        let r = &base.roadmap;
        SavedRoadmap {
            nodes: r.nodes().iter().map(|n| saved_config(&n.config)).collect(),
            edges: r
                .edges()
                .iter()
                .map(|&(a, b)| (a as u32, b as u32))
                .collect(),
            sources: r.nodes().iter().map(|n| n.source).collect(),
            iterations: base.iterations,
            collision_checks: base.validator.checks(),
        }
    }
}

impl PlannerBase {
    /// Puts `saved` back into this base, which must be fresh (only the start
    /// and the goal) and on the problem `saved` came from. Nothing in it is
    /// trusted: a checkpoint's hash is no defence against whoever can write
    /// the file, and one edge through a wall would publish a colliding
    /// path. So the file must describe a roadmap of this problem, every
    /// node must be free under this base's validator (which checked it when
    /// the run made it), and every edge must be free of `world`'s obstacles
    /// ([`motion_is_free`]). The checks are not counted in
    /// `collision_checks`, which is put back as saved.
    pub fn restore(
        &mut self,
        saved: &SavedRoadmap,
        world: &CollisionWorld,
    ) -> Result<(), RestoreError> {
        let n = self.roadmap.node_count();
        if n != 2 || !self.roadmap.edges().is_empty() {
            return Err(RestoreError::NotFresh(n));
        }
        if saved.nodes.len() < 2 {
            return Err(RestoreError::TooFew(saved.nodes.len()));
        }
        for (which, i, q) in [
            ("start", 0, &self.problem.start),
            ("goal", 1, &self.problem.goal),
        ] {
            if saved.nodes[i] != saved_config(q) {
                return Err(RestoreError::OtherProblem { which });
            }
        }
        let nodes: Vec<Config> = saved
            .nodes
            .iter()
            .enumerate()
            .map(|(i, s)| config_of_saved(s).ok_or(RestoreError::BadNode(i)))
            .collect::<Result<_, _>>()?;
        if saved.sources.len() != nodes.len() {
            return Err(RestoreError::Sources {
                sources: saved.sources.len(),
                nodes: nodes.len(),
            });
        }
        let count = nodes.len() as u64;
        // A repeated edge would be dropped by `connect`, leaving fewer
        // edges than the file counts.
        let mut seen = std::collections::HashSet::with_capacity(saved.edges.len());
        for (index, &(a, b)) in saved.edges.iter().enumerate() {
            if a == b || u64::from(a.max(b)) >= count || !seen.insert((a.min(b), a.max(b))) {
                return Err(RestoreError::BadEdge { index, a, b });
            }
        }
        let (space, validator) = (&self.problem.space, &self.validator);
        if let Some(i) = nodes
            .iter()
            .position(|q| !(space.contains(q) && validator.is_free(q)))
        {
            return Err(RestoreError::NodeNotFree(i));
        }
        let step = self.settings.resolution / 2.0;
        let bad = first_failing(saved.edges.len(), |i| {
            let (a, b) = saved.edges[i];
            motion_is_free(world, space, &nodes[a as usize], &nodes[b as usize], step)
        });
        if let Some(index) = bad {
            let (a, b) = saved.edges[index];
            return Err(RestoreError::EdgeNotFree { index, a, b });
        }
        // Everything checked: from here on nothing fails halfway.
        let mut roadmap = Roadmap::new(self.problem.space.clone());
        let mut added = 0usize;
        let mut add_up_to = |roadmap: &mut Roadmap, last: usize| {
            while added <= last {
                roadmap.add_node(nodes[added], saved.sources[added]);
                added += 1;
            }
        };
        add_up_to(&mut roadmap, 1);
        for &(a, b) in &saved.edges {
            add_up_to(&mut roadmap, a.max(b) as usize);
            roadmap.connect(a as usize, b as usize);
        }
        add_up_to(&mut roadmap, nodes.len() - 1);
        self.roadmap = roadmap;
        self.iterations = saved.iterations;
        self.validator.set_checks(saved.collision_checks);
        Ok(())
    }

    /// Whether `waypoints` (a saved solution) is a path of this problem:
    /// from its start to its goal, each step free of `world`'s obstacles
    /// ([`motion_is_free`]).
    pub fn check_saved_path(
        &self,
        waypoints: &[StoredConfig],
        world: &CollisionWorld,
    ) -> Result<(), RestoreError> {
        let path: Option<Vec<Config>> = waypoints.iter().map(config_of_saved).collect();
        let Some(path) = path else {
            return Err(RestoreError::Path(
                "has a waypoint that is not a configuration",
            ));
        };
        let space = &self.problem.space;
        let (start, goal) = (&self.problem.start, &self.problem.goal);
        let same = |a: &Config, b: &Config| space.distance(a, b) <= 1e-5;
        if !(path.first().is_some_and(|q| same(q, start))
            && path.last().is_some_and(|q| same(q, goal)))
        {
            return Err(RestoreError::Path(
                "does not go from this problem's start to its goal",
            ));
        }
        let step = self.settings.resolution / 2.0;
        let steps = path.len().saturating_sub(1);
        let bad = first_failing(steps, |i| {
            motion_is_free(world, space, &path[i], &path[i + 1], step)
        });
        match bad {
            Some(_) => Err(RestoreError::Path("has a step that is not a free motion")),
            None => Ok(()),
        }
    }
}

/// Whether the motion from `a` to `b` (lerp and slerp) is free of
/// `world`'s obstacles, checked at steps that move no point of the part
/// more than `step`: a re-check of an edge the planner certified, which
/// never refuses one (every configuration of a certified motion is free of
/// the obstacles themselves) and finds any motion through a wall or a sheet
/// while `step` is below the part's thickness.
///
/// Not the planner's own check, for two reasons: an edge that the planner
/// cut where its motion was blocked, or that a shortcut split, was checked
/// at the steps of the motion it came from, which a fresh stepping of the
/// edge does not repeat; and its obstacles are grown by δ/2, which a
/// configuration between two of the planner's checks may come closer to.
pub fn motion_is_free(
    world: &CollisionWorld,
    space: &ConfigSpace,
    a: &Config,
    b: &Config,
    step: Real,
) -> bool {
    let steps = ((space.distance(a, b) / step).ceil() as usize).max(1);
    (0..=steps).all(|i| world.is_free(&space.interpolate(a, b, i as Real / steps as Real)))
}

/// The smallest `i < n` for which `ok(i)` is false, on every core: a
/// checkpoint of 200,000 edges takes seconds to re-check.
fn first_failing(n: usize, ok: impl Fn(usize) -> bool + Sync) -> Option<usize> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(16);
    let chunk = n.div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let ok = &ok;
        let parts: Vec<_> = (0..n)
            .step_by(chunk)
            .map(|from| scope.spawn(move || (from..(from + chunk).min(n)).find(|&i| !ok(i))))
            .collect();
        parts
            .into_iter()
            .filter_map(|p| p.join().ok().flatten())
            .min()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{BiRrt, Planner, PlannerSettings, Problem};
    use crate::scene::Scene;

    fn scene() -> Scene {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        Scene::load(root.join("scenes/narrow_tunnels.toml")).unwrap()
    }

    fn birrt(scene: &Scene, seed: u64) -> BiRrt {
        let settings = PlannerSettings {
            seed,
            ..PlannerSettings::for_scene(scene)
        };
        BiRrt::new(Problem::of(scene), &scene.world, settings).unwrap()
    }

    #[test]
    fn a_restored_roadmap_is_the_saved_one_components_included() {
        let scene = scene();
        let mut p = birrt(&scene, 3);
        for _ in 0..3000 {
            p.step();
        }
        let saved = SavedRoadmap::of(p.base());
        assert!(saved.nodes.len() > 100, "{} nodes", saved.nodes.len());
        let mut q = birrt(&scene, 99);
        q.base_mut().restore(&saved, &scene.world).unwrap();
        let (a, b) = (&p.base().roadmap, &q.base().roadmap);
        assert_eq!(SavedRoadmap::of(q.base()), saved);
        assert_eq!(a.component_count(), b.component_count());
        for id in 0..a.node_count() {
            assert_eq!(a.component_of(id), b.component_of(id), "node {id}");
        }
        assert_eq!(q.base().stats(), p.base().stats());
        // The rebuilt nearest-neighbour indexes answer as the originals.
        let probe = scene.goal;
        for c in a.component_ids() {
            assert_eq!(a.nearest_in(c, &probe), b.nearest_in(c, &probe));
        }
    }

    #[test]
    fn a_roadmap_from_another_problem_or_a_broken_one_is_refused() {
        let scene = scene();
        let mut p = birrt(&scene, 3);
        for _ in 0..200 {
            p.step();
        }
        let saved = SavedRoadmap::of(p.base());
        let fresh = || birrt(&scene, 1);

        let mut moved = saved.clone();
        moved.nodes[1][0] += 0.01;
        assert_eq!(
            fresh().base_mut().restore(&moved, &scene.world),
            Err(RestoreError::OtherProblem { which: "goal" })
        );
        let mut nan = saved.clone();
        nan.nodes[2][1] = Real::NAN;
        assert_eq!(
            fresh().base_mut().restore(&nan, &scene.world),
            Err(RestoreError::BadNode(2))
        );
        let mut twice = saved.clone();
        let (a, b) = twice.edges[0];
        twice.edges.push((b, a));
        assert!(matches!(
            fresh().base_mut().restore(&twice, &scene.world),
            Err(RestoreError::BadEdge { .. })
        ));
        let mut edge = saved.clone();
        edge.edges.push((0, saved.nodes.len() as u32));
        assert!(matches!(
            fresh().base_mut().restore(&edge, &scene.world),
            Err(RestoreError::BadEdge { .. })
        ));
        let mut twice = fresh();
        twice.base_mut().restore(&saved, &scene.world).unwrap();
        assert!(matches!(
            twice.base_mut().restore(&saved, &scene.world),
            Err(RestoreError::NotFresh(_))
        ));
        assert_eq!(
            fresh()
                .base_mut()
                .restore(&SavedRoadmap::default(), &scene.world),
            Err(RestoreError::TooFew(0))
        );
    }

    #[test]
    fn a_forged_roadmap_or_path_through_a_wall_is_refused() {
        // narrow_tunnels' start and goal are in different chambers: the
        // straight motion between them goes through the plates.
        let scene = scene();
        let fresh = || birrt(&scene, 1);
        let (start, goal) = (saved_config(&scene.start), saved_config(&scene.goal));
        let forged = SavedRoadmap {
            nodes: vec![start, goal],
            edges: vec![(0, 1)],
            sources: vec![NodeSource::Start, NodeSource::Goal],
            iterations: 1,
            collision_checks: 1,
        };
        assert_eq!(
            fresh().base_mut().restore(&forged, &scene.world),
            Err(RestoreError::EdgeNotFree {
                index: 0,
                a: 0,
                b: 1
            })
        );
        assert!(matches!(
            fresh()
                .base()
                .check_saved_path(&[start, goal], &scene.world),
            Err(RestoreError::Path(_))
        ));
        // A node inside an obstacle, or outside the bounds.
        let plate = scene.world.obstacles[0].pose.translation.vector;
        for bad in [
            [plate.x, plate.y, plate.z, 0.0, 0.0, 0.0, 1.0],
            [40.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        ] {
            let node = SavedRoadmap {
                nodes: vec![start, goal, bad],
                edges: vec![],
                sources: vec![NodeSource::Start, NodeSource::Goal, NodeSource::Random],
                ..forged.clone()
            };
            assert_eq!(
                fresh().base_mut().restore(&node, &scene.world),
                Err(RestoreError::NodeNotFree(2))
            );
        }
        // A real run's roadmap and a real path still pass, and the checks
        // made to verify them are not counted.
        let mut p = birrt(&scene, 3);
        for _ in 0..2000 {
            p.step();
        }
        let saved = SavedRoadmap::of(p.base());
        let mut q = fresh();
        q.base_mut().restore(&saved, &scene.world).unwrap();
        assert_eq!(q.base().validator.checks(), saved.collision_checks);
        let route: Vec<StoredConfig> = scene.route.iter().map(saved_config).collect();
        let space = &scene.space;
        let dense: Vec<StoredConfig> = (0..route.len() - 1)
            .flat_map(|i| {
                let (a, b) = (&scene.route[i], &scene.route[i + 1]);
                (0..50).map(move |k| saved_config(&space.interpolate(a, b, k as Real / 50.0)))
            })
            .chain(std::iter::once(*route.last().unwrap()))
            .collect();
        assert_eq!(q.base().check_saved_path(&dense, &scene.world), Ok(()));
    }
}
