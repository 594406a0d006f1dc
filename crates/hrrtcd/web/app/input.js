// Driving the part as a 6D mouse does: keys (and shift-drag) move the
// device pose, with no force feedback. The page holds the device while it
// sends states; Escape lets it go. Speeds are a person's at a desk, about
// 10 cm and 35° a second.

import * as THREE from 'three';

const SPEED = 0.1; // m/s
const TURN = 0.6; // rad/s
const FINE = 0.2; // with Alt held

// key -> [axis, sign] for translation, in scene axes.
const MOVE = { d: [0, 1], a: [0, -1], w: [1, 1], s: [1, -1], r: [2, 1], f: [2, -1] };
// key -> [axis, sign] for rotation about scene axes.
const TURNS = { i: [0, 1], k: [0, -1], o: [1, 1], u: [1, -1], l: [2, 1], j: [2, -1] };
const AXES = [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)];

export class Mouse6D {
  constructor(element, camera, controls) {
    this.held = new Set();
    this.position = new THREE.Vector3();
    this.orientation = new THREE.Quaternion();
    this.driving = false;
    this.camera = camera;
    this.controls = controls;
    this.fine = false;
    window.addEventListener('keydown', (e) => {
      this.fine = e.altKey;
      const k = e.key.toLowerCase();
      if (k === 'escape') { this.driving = false; this.held.clear(); return; }
      if (k in MOVE || k in TURNS) {
        this.held.add(k);
        this.driving = true;
        e.preventDefault();
      }
    });
    window.addEventListener('keyup', (e) => {
      this.fine = e.altKey;
      this.held.delete(e.key.toLowerCase());
    });
    window.addEventListener('blur', () => this.held.clear());
    // Shift-drag moves the part in the view plane; without shift the mouse
    // turns the camera.
    element.addEventListener('pointermove', (e) => {
      this.controls.enabled = !e.shiftKey;
      if (!(e.shiftKey && e.buttons)) return;
      const distance = this.camera.position.distanceTo(this.position);
      const perPixel = (2 * distance * Math.tan((this.camera.fov * Math.PI) / 360)) / element.clientHeight;
      const right = new THREE.Vector3().setFromMatrixColumn(this.camera.matrixWorld, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(this.camera.matrixWorld, 1);
      this.position.addScaledVector(right, e.movementX * perPixel).addScaledVector(up, -e.movementY * perPixel);
      this.driving = true;
    });
  }

  /// Puts the device at `pose` (the scene's start, or where the part is).
  place(pose) {
    this.position.fromArray(pose.position);
    this.orientation.fromArray(pose.orientation);
  }

  /// Moves by what the held keys say over `dt` seconds.
  step(dt) {
    const scale = this.fine ? FINE : 1;
    for (const k of this.held) {
      if (k in MOVE) {
        const [axis, sign] = MOVE[k];
        this.position.addScaledVector(AXES[axis], sign * SPEED * scale * dt);
      } else if (k in TURNS) {
        const [axis, sign] = TURNS[k];
        const q = new THREE.Quaternion().setFromAxisAngle(AXES[axis], sign * TURN * scale * dt);
        this.orientation.premultiply(q).normalize();
      }
    }
  }

  pose() {
    return { position: this.position.toArray(), orientation: this.orientation.toArray() };
  }
}
