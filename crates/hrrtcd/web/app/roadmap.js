// The roadmap as it grows, from the daemon's roadmap deltas and, when the
// page missed some, from `get_roadmap` pages (PROTOCOL.md section 9): each
// edge a line segment between its nodes' positions, coloured by where its
// newer node came from (random, operator, contact). The view holds nodes
// [0, n) and edges [0, e) as the daemon numbers them; a delta or page
// gives it what lies past those, and one that starts beyond them tells the
// caller to catch up by pages. A new generation (a reset, a new scene)
// starts a new roadmap.

import * as THREE from 'three';

/// The most edges drawn; beyond, the count goes on but nothing is added.
export const MAX_EDGES = 400000;

export const SOURCE_COLORS = {
  start: [1, 1, 1], goal: [1, 1, 1],
  random: [0.45, 0.55, 0.95], operator: [0.3, 0.9, 0.45], contact: [1.0, 0.45, 0.3], shortcut: [0.8, 0.8, 0.8],
};
const UNKNOWN = [0.5, 0.5, 0.5];

export class RoadmapView {
  constructor(parent) {
    this.positions = new Float32Array(6 * MAX_EDGES);
    this.colors = new Float32Array(6 * MAX_EDGES);
    const g = new THREE.BufferGeometry();
    this.positionAttr = new THREE.BufferAttribute(this.positions, 3);
    this.colorAttr = new THREE.BufferAttribute(this.colors, 3);
    for (const attr of [this.positionAttr, this.colorAttr]) {
      if (attr.setUsage) attr.setUsage(THREE.DynamicDrawUsage);
    }
    g.setAttribute('position', this.positionAttr);
    g.setAttribute('color', this.colorAttr);
    g.setDrawRange(0, 0);
    const vertexColors = THREE.VertexColors !== undefined ? THREE.VertexColors : true;
    this.lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors, transparent: true, opacity: 0.7 }));
    this.lines.frustumCulled = false;
    parent.add(this.lines);
    this.clear();
  }

  clear(generation = this.generation || 0) {
    this.generation = generation;
    // The nodes [0, held.nodes): positions flat (x, y, z each), sources.
    this.xyz = [];
    this.sources = [];
    // Lines drawn, and the nodes and edges held (past MAX_EDGES, held and
    // counted but not drawn).
    this.edges = 0;
    this.held = { nodes: 0, edges: 0 };
    this.gaps = 0;
    this.bySource = {};
    this.dirtyFrom = null;
    this.lines.geometry.setDrawRange(0, 0);
  }

  /// Takes from a delta or a page what lies past what the view holds;
  /// false when it starts beyond that (deltas were missed), and then takes
  /// nothing. A piece of another generation first clears the view.
  take(d) {
    const generation = d.generation === undefined ? this.generation : d.generation;
    // An older daemon's delta has no generation: node 0 begins a roadmap.
    if (generation !== this.generation || (d.generation === undefined && d.first_node === 0)) {
      this.clear(generation);
    }
    const firstEdge = d.first_edge === undefined ? this.held.edges : d.first_edge;
    if (d.first_node > this.held.nodes || firstEdge > this.held.edges) {
      this.gaps++;
      return false;
    }
    for (let i = this.held.nodes - d.first_node; i < d.nodes.length; i++) {
      const n = d.nodes[i];
      const source = d.sources ? d.sources[i] : null;
      this.xyz.push(n.position[0], n.position[1], n.position[2]);
      this.sources.push(source);
      this.bySource[source || 'unknown'] = (this.bySource[source || 'unknown'] || 0) + 1;
    }
    this.held.nodes = this.sources.length;
    for (let j = this.held.edges - firstEdge; j < d.edges.length; j++) {
      this.draw(d.edges[j]);
      this.held.edges++;
    }
    this.lines.geometry.setDrawRange(0, 2 * this.edges);
    return true;
  }

  /// One edge's line, between two nodes the view holds.
  draw([a, b]) {
    if (a >= this.held.nodes || b >= this.held.nodes || this.edges >= MAX_EDGES) return;
    const color = SOURCE_COLORS[this.sources[Math.max(a, b)]] || UNKNOWN;
    const at = 6 * this.edges;
    if (this.dirtyFrom === null) this.dirtyFrom = this.edges;
    this.positions.set(this.xyz.slice(3 * a, 3 * a + 3), at);
    this.positions.set(this.xyz.slice(3 * b, 3 * b + 3), at + 3);
    this.colors.set([...color, ...color], at);
    this.edges++;
  }

  /// Uploads only the edges added since the last frame.
  flush() {
    if (this.dirtyFrom === null) return;
    const offset = 6 * this.dirtyFrom;
    const count = 6 * (this.edges - this.dirtyFrom);
    for (const attr of [this.positionAttr, this.colorAttr]) {
      if (attr.addUpdateRange) {
        attr.clearUpdateRanges();
        attr.addUpdateRange(offset, count);
      } else {
        attr.updateRange.offset = offset;
        attr.updateRange.count = count;
      }
      attr.needsUpdate = true;
    }
    this.dirtyFrom = null;
  }
}
