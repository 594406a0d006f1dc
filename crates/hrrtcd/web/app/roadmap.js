// The roadmap as it grows, from the daemon's roadmap deltas: each edge a
// line segment between its nodes' positions, coloured by where its newer
// node came from (random, operator, contact). A delta with first_node 0
// starts a new roadmap. Edges to nodes this page never received (it joined
// late, or a slow tab lost deltas) are left out, as PROTOCOL.md section 9
// says.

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

  clear() {
    // Node number -> [x, y, z, source]; a Map, since deltas may skip.
    this.nodes = new Map();
    this.edges = 0;
    this.received = { nodes: 0, edges: 0 };
    this.bySource = {};
    this.dirtyFrom = null;
    this.lines.geometry.setDrawRange(0, 0);
  }

  onDelta(d) {
    if (d.first_node === 0) this.clear();
    d.nodes.forEach((n, i) => {
      const source = d.sources ? d.sources[i] : null;
      // Beyond what can be drawn, nodes are counted, not kept.
      if (this.nodes.size >= MAX_EDGES + 1) return;
      this.nodes.set(d.first_node + i, [n.position[0], n.position[1], n.position[2], source]);
      this.bySource[source || 'unknown'] = (this.bySource[source || 'unknown'] || 0) + 1;
    });
    this.received.nodes += d.nodes.length;
    this.received.edges += d.edges.length;
    for (const [a, b] of d.edges) {
      const [p, q] = [this.nodes.get(a), this.nodes.get(b)];
      if (!p || !q || this.edges >= MAX_EDGES) continue;
      const color = SOURCE_COLORS[(a > b ? p : q)[3]] || UNKNOWN;
      const at = 6 * this.edges;
      if (this.dirtyFrom === null) this.dirtyFrom = this.edges;
      this.positions.set([p[0], p[1], p[2], q[0], q[1], q[2]], at);
      this.colors.set([...color, ...color], at);
      this.edges++;
    }
    this.lines.geometry.setDrawRange(0, 2 * this.edges);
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
