// The 3D view: the scene's obstacles and bounds as get_scene and get_mesh
// give them, the part at the operator's handle (the device, a wireframe)
// and at its pose after the contact response (the proxy, solid), the
// contact point and normal, the H-RRT-C sampling ellipse, and the path.
// The scene frame is right-handed with Z up, as three.js's with camera.up
// set to Z: poses go in unchanged.

import * as THREE from 'three';
import { OrbitControls } from '/three/examples/jsm/controls/OrbitControls.js';

const COLORS = { obstacle: 0x8a94a6, part: 0xe8a33d, handle: 0x6fb3ff, contact: 0xff4d6d, ellipse: 0xffd166, path: 0x06d6a0, bounds: 0x3a4150 };

// Buffer geometries by their r111 names, or their later ones.
const BoxGeometry = THREE.BoxBufferGeometry || THREE.BoxGeometry;
const SphereGeometry = THREE.SphereBufferGeometry || THREE.SphereGeometry;

function setPose(object, pose) {
  object.position.fromArray(pose.position);
  object.quaternion.fromArray(pose.orientation);
}

/// A three.js geometry for a protocol Shape, its mesh chunks fetched.
async function geometry(connection, shape) {
  if (shape.kind === 'box') return [new BoxGeometry(...shape.size)];
  const parts = [];
  for (let chunk = 0; chunk < shape.chunks; chunk++) {
    const c = await connection.request('get_mesh', { mesh: shape.mesh, chunk });
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(c.positions, 3));
    g.setIndex(c.indices);
    g.computeVertexNormals();
    parts.push(g);
  }
  return parts;
}

function solid(geometries, material) {
  const group = new THREE.Group();
  for (const g of geometries) group.add(new THREE.Mesh(g, material));
  return group;
}

export class SceneView {
  constructor(canvas) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    this.renderer.setClearColor(0x14171c);
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.005, 100);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(1.2, -1.4, 0.9);
    this.controls = new OrbitControls(this.camera, canvas);
    this.scene = new THREE.Scene();
    // Everything of the scene frame hangs here, so that XR can place it.
    this.root = new THREE.Group();
    this.scene.add(this.root);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x30343c, 0.9));
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(1, -2, 3);
    this.scene.add(sun);

    this.obstacles = new THREE.Group();
    this.root.add(this.obstacles);
    this.contact = new THREE.Group();
    this.contact.visible = false;
    this.contactPoint = new THREE.Mesh(new SphereGeometry(0.004, 12, 8), new THREE.MeshBasicMaterial({ color: COLORS.contact }));
    this.contactNormal = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.08, COLORS.contact);
    this.contact.add(this.contactPoint, this.contactNormal);
    this.root.add(this.contact);
    this.ellipse = new THREE.LineLoop(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: COLORS.ellipse }));
    this.ellipse.visible = false;
    this.ellipse.frustumCulled = false;
    this.root.add(this.ellipse);
    // The path is drawn over everything: it is what the planner found.
    this.path = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: COLORS.path, depthTest: false }));
    this.path.renderOrder = 2;
    this.path.frustumCulled = false;
    this.path.visible = false;
    this.root.add(this.path);
    this.part = null;
    this.handle = null;
    this.info = null;
  }

  /// Loads the daemon's scene into the view; replaces the one before.
  async load(connection) {
    const first = await connection.request('get_scene', { first: 0 });
    const obstacles = [...first.obstacles];
    while (obstacles.length < first.obstacles_total) {
      const page = await connection.request('get_scene', { first: obstacles.length });
      obstacles.push(...page.obstacles);
    }
    this.obstacles.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
    while (this.obstacles.children.length) this.obstacles.remove(this.obstacles.children[0]);
    const material = new THREE.MeshStandardMaterial({ color: COLORS.obstacle, roughness: 0.8, side: THREE.DoubleSide });
    for (const o of obstacles) {
      const object = solid(await geometry(connection, o.shape), material);
      setPose(object, o.pose);
      object.name = o.name;
      this.obstacles.add(object);
    }
    const { min, max } = first.bounds;
    const size = [0, 1, 2].map((k) => max[k] - min[k]);
    const box = new THREE.LineSegments(new THREE.EdgesGeometry(new BoxGeometry(...size)), new THREE.LineBasicMaterial({ color: COLORS.bounds }));
    box.position.fromArray([0, 1, 2].map((k) => (max[k] + min[k]) / 2));
    this.obstacles.add(box);

    const partGeometry = await geometry(connection, first.part);
    if (this.part) this.root.remove(this.part, this.handle);
    this.part = solid(partGeometry, new THREE.MeshStandardMaterial({ color: COLORS.part, roughness: 0.5 }));
    this.handle = solid(partGeometry, new THREE.MeshBasicMaterial({ color: COLORS.handle, wireframe: true, transparent: true, opacity: 0.5 }));
    setPose(this.part, first.start);
    setPose(this.handle, first.start);
    this.root.add(this.part, this.handle);
    this.info = first;

    const centre = new THREE.Vector3().fromArray(box.position.toArray());
    const radius = Math.hypot(...size) / 2;
    this.controls.target.copy(centre);
    this.camera.position.copy(centre).add(new THREE.Vector3(1.1, -1.6, 1.0).multiplyScalar(radius));
    this.camera.near = radius / 100;
    this.camera.far = radius * 20;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    return { obstacles: obstacles.length };
  }

  /// The part where the planner sees it, and what it makes of the contact.
  showFeedback(fb) {
    if (this.part && fb.pose) setPose(this.part, fb.pose);
    if (this.handle && fb.handle) setPose(this.handle, fb.handle);
    this.contact.visible = !!fb.plane;
    if (fb.plane) {
      this.contactPoint.position.fromArray(fb.plane.point);
      this.contactNormal.position.fromArray(fb.plane.point);
      this.contactNormal.setDirection(new THREE.Vector3().fromArray(fb.plane.normal));
    }
    this.ellipse.visible = !!fb.ellipse;
    if (fb.ellipse) {
      const e = fb.ellipse;
      const c = new THREE.Vector3().fromArray(e.center);
      const a = new THREE.Vector3().fromArray(e.major_axis);
      const b = new THREE.Vector3().fromArray(e.normal).cross(a);
      const points = [];
      for (let i = 0; i < 64; i++) {
        const s = (2 * Math.PI * i) / 64;
        points.push(c.clone().addScaledVector(a, e.semi_major * Math.cos(s)).addScaledVector(b, e.semi_minor * Math.sin(s)));
      }
      this.ellipse.geometry.setFromPoints(points);
    }
  }

  /// The part where this page holds it (while it drives, before feedback).
  showHandle(pose) {
    if (this.handle) setPose(this.handle, pose);
  }

  showPath(path) {
    this.path.geometry.setFromPoints(path.waypoints.map((w) => new THREE.Vector3().fromArray(w.position)));
    this.path.visible = true;
  }

  clearPath() {
    this.path.visible = false;
  }

  /// Where each obstacle lands on the screen: its bounding box's corners
  /// projected, as {left, top, right, bottom} in CSS pixels.
  obstacleRects() {
    const canvas = this.renderer.domElement;
    const rects = [];
    for (const o of this.obstacles.children) {
      if (o.isLineSegments) continue;
      const box = new THREE.Box3().setFromObject(o);
      const xs = [];
      const ys = [];
      for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y]) for (const z of [box.min.z, box.max.z]) {
        const p = new THREE.Vector3(x, y, z).project(this.camera);
        xs.push(((p.x + 1) / 2) * canvas.clientWidth);
        ys.push(((1 - p.y) / 2) * canvas.clientHeight);
      }
      rects.push({ name: o.name, left: Math.min(...xs), right: Math.max(...xs), top: Math.min(...ys), bottom: Math.max(...ys) });
    }
    return rects;
  }

  resize() {
    const canvas = this.renderer.domElement;
    const [w, h] = [canvas.clientWidth, canvas.clientHeight];
    const dpr = window.devicePixelRatio;
    if (canvas.width !== Math.floor(w * dpr) || canvas.height !== Math.floor(h * dpr)) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
    }
  }

  render() {
    this.resize();
    this.renderer.render(this.scene, this.camera);
  }
}
