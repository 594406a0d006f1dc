//! The roadmap: configurations (nodes), valid local paths between them
//! (edges) and their connected components, each with its own
//! nearest-neighbour index.
//!
//! Edges are undirected; `edge_count` counts each connection as two directed
//! edges, as the paper's tables and HPP do (edges ≈ 2 × nodes for a tree).
//! Nodes and edges are also kept in insertion order so that observers (the
//! daemon's roadmap stream, figures) can read what is new since they last
//! looked.

use std::cmp::Ordering;
use std::collections::{BTreeSet, BinaryHeap};

use crate::nn::NearestNeighbors;
use crate::space::ConfigSpace;
use crate::{Config, Real};

pub type NodeId = usize;
pub type ComponentId = usize;

/// Where a roadmap node came from: the problem's start and goal, or one of
/// the planner's three sources (paper, Algorithm 2). A path waypoint that
/// is no node (a point a shortcut made) is `Shortcut`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeSource {
    Start,
    Goal,
    /// A random configuration, or a point RRT's extension towards one
    /// reached.
    Random,
    /// The operator's device configuration q_device (human mode).
    Operator,
    /// A contact configuration from the contact shooter.
    Contact,
    /// Not a node: a point of a shortened path.
    Shortcut,
}

impl NodeSource {
    pub fn as_str(self) -> &'static str {
        match self {
            NodeSource::Start => "start",
            NodeSource::Goal => "goal",
            NodeSource::Random => "random",
            NodeSource::Operator => "operator",
            NodeSource::Contact => "contact",
            NodeSource::Shortcut => "shortcut",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Node {
    pub config: Config,
    pub component: ComponentId,
    pub neighbors: Vec<NodeId>,
    pub source: NodeSource,
}

#[derive(Clone, Debug)]
struct Component {
    nodes: Vec<NodeId>,
    nn: NearestNeighbors,
}

#[derive(Clone, Debug)]
pub struct Roadmap {
    space: ConfigSpace,
    nodes: Vec<Node>,
    /// Undirected edges in insertion order.
    edges: Vec<(NodeId, NodeId)>,
    /// Slots of merged-away components are `None`.
    components: Vec<Option<Component>>,
    /// Ids of the live components, ordered (iteration order is part of a
    /// run's determinism).
    live: BTreeSet<ComponentId>,
}

impl Roadmap {
    pub fn new(space: ConfigSpace) -> Self {
        Roadmap {
            space,
            nodes: Vec::new(),
            edges: Vec::new(),
            components: Vec::new(),
            live: BTreeSet::new(),
        }
    }

    pub fn space(&self) -> &ConfigSpace {
        &self.space
    }

    /// Adds a node from `source` in a component of its own.
    pub fn add_node(&mut self, config: Config, source: NodeSource) -> NodeId {
        let id = self.nodes.len();
        let component = self.components.len();
        let mut nn = NearestNeighbors::new(self.space.radius);
        nn.insert(id as u32, &config);
        self.components.push(Some(Component {
            nodes: vec![id],
            nn,
        }));
        self.live.insert(component);
        self.nodes.push(Node {
            config,
            component,
            neighbors: Vec::new(),
            source,
        });
        id
    }

    /// Records a validated local path between `a` and `b`, merging their
    /// components (the smaller into the larger).
    pub fn connect(&mut self, a: NodeId, b: NodeId) {
        if a == b || self.nodes[a].neighbors.contains(&b) {
            return;
        }
        self.nodes[a].neighbors.push(b);
        self.nodes[b].neighbors.push(a);
        self.edges.push((a, b));
        let (ca, cb) = (self.nodes[a].component, self.nodes[b].component);
        if ca == cb {
            return;
        }
        let size = |c: ComponentId| self.components[c].as_ref().map_or(0, |c| c.nodes.len());
        let (keep, gone) = if size(ca) >= size(cb) {
            (ca, cb)
        } else {
            (cb, ca)
        };
        let moved = self.components[gone].take().expect("live component");
        for &n in &moved.nodes {
            self.nodes[n].component = keep;
        }
        let kept = self.components[keep].as_mut().expect("live component");
        kept.nodes.extend_from_slice(&moved.nodes);
        kept.nn.absorb(moved.nn);
        self.live.remove(&gone);
    }

    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id]
    }

    pub fn config(&self, id: NodeId) -> &Config {
        &self.nodes[id].config
    }

    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Undirected edges, oldest first.
    pub fn edges(&self) -> &[(NodeId, NodeId)] {
        &self.edges
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Directed edges: two per connection.
    pub fn edge_count(&self) -> usize {
        2 * self.edges.len()
    }

    pub fn component_count(&self) -> usize {
        self.live.len()
    }

    pub fn component_of(&self, n: NodeId) -> ComponentId {
        self.nodes[n].component
    }

    pub fn same_component(&self, a: NodeId, b: NodeId) -> bool {
        self.nodes[a].component == self.nodes[b].component
    }

    /// Ids of the live components, in creation order.
    pub fn component_ids(&self) -> Vec<ComponentId> {
        self.live.iter().copied().collect()
    }

    pub fn component_size(&self, c: ComponentId) -> usize {
        self.components[c].as_ref().map_or(0, |c| c.nodes.len())
    }

    /// The node of component `c` nearest to `q`, with its distance.
    pub fn nearest_in(&self, c: ComponentId, q: &Config) -> Option<(NodeId, Real)> {
        let comp = self.components.get(c)?.as_ref()?;
        comp.nn.nearest(q).map(|(id, d)| (id as NodeId, d))
    }

    /// Up to `k` nodes of component `c` nearest to `q`, nearest first.
    pub fn nearest_k_in(&self, c: ComponentId, q: &Config, k: usize) -> Vec<(NodeId, Real)> {
        let Some(Some(comp)) = self.components.get(c) else {
            return Vec::new();
        };
        comp.nn
            .nearest_k(q, k)
            .into_iter()
            .map(|(id, d)| (id as NodeId, d))
            .collect()
    }

    /// The shortest path in the graph from `a` to `b` (Dijkstra, edge length
    /// = metric distance), as node ids from `a` to `b`.
    pub fn shortest_path(&self, a: NodeId, b: NodeId) -> Option<Vec<NodeId>> {
        if !self.same_component(a, b) {
            return None;
        }
        #[derive(PartialEq)]
        struct Entry(Real, NodeId);
        impl Eq for Entry {}
        impl PartialOrd for Entry {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }
        impl Ord for Entry {
            fn cmp(&self, o: &Self) -> Ordering {
                o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
            }
        }
        let mut dist = vec![Real::INFINITY; self.nodes.len()];
        let mut prev = vec![usize::MAX; self.nodes.len()];
        let mut heap = BinaryHeap::new();
        dist[a] = 0.0;
        heap.push(Entry(0.0, a));
        while let Some(Entry(d, n)) = heap.pop() {
            if n == b {
                break;
            }
            if d > dist[n] {
                continue;
            }
            for &m in &self.nodes[n].neighbors {
                let nd = d + self
                    .space
                    .distance(&self.nodes[n].config, &self.nodes[m].config);
                if nd < dist[m] {
                    dist[m] = nd;
                    prev[m] = n;
                    heap.push(Entry(nd, m));
                }
            }
        }
        let mut path = vec![b];
        while *path.last()? != a {
            let p = prev[*path.last()?];
            if p == usize::MAX {
                return None;
            }
            path.push(p);
        }
        path.reverse();
        Some(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::na::{Point3, Translation3, UnitQuaternion};

    fn at(x: Real) -> Config {
        Config::from_parts(Translation3::new(x, 0.0, 0.0), UnitQuaternion::identity())
    }

    #[test]
    fn components_merge_and_counts_follow_the_paper() {
        let space = ConfigSpace::new(
            Point3::new(-10.0, -1.0, -1.0),
            Point3::new(10.0, 1.0, 1.0),
            0.1,
        );
        let mut r = Roadmap::new(space);
        let ids: Vec<NodeId> = (0..5)
            .map(|i| r.add_node(at(i as Real), NodeSource::Random))
            .collect();
        assert_eq!(r.component_count(), 5);
        r.connect(ids[0], ids[1]);
        r.connect(ids[3], ids[4]);
        r.connect(ids[1], ids[0]); // duplicate: ignored
        assert_eq!(r.component_count(), 3);
        assert_eq!(r.edge_count(), 4);
        assert!(!r.same_component(ids[0], ids[4]));
        r.connect(ids[1], ids[3]);
        assert!(r.same_component(ids[0], ids[4]));
        assert_eq!(r.component_count(), 2);
        // The merged component's index finds nodes from both halves.
        let c = r.component_of(ids[0]);
        assert_eq!(r.nearest_in(c, &at(4.2)).unwrap().0, ids[4]);
        assert_eq!(r.nearest_in(c, &at(0.1)).unwrap().0, ids[0]);
        assert_eq!(r.shortest_path(ids[0], ids[4]).unwrap(), vec![0, 1, 3, 4]);
        assert!(r.shortest_path(ids[0], ids[2]).is_none());
    }
}
