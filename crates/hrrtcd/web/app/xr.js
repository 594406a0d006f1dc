// WebXR: an "Enter VR" button when the browser has an immersive VR
// session, and the first controller as the device. The scene frame (Z up)
// is turned to XR's (Y up) and put at a standing person's hands; the
// controller's pose is brought back into the scene frame for the daemon.

import * as THREE from 'three';

const TABLE_HEIGHT = 1.0; // m: where the scene's origin sits in the room

export async function offerXr(button, view, onPose) {
  const xr = view.renderer.xr || view.renderer.vr;
  if (!navigator.xr || !xr || !(await navigator.xr.isSessionSupported('immersive-vr').catch(() => false))) {
    return false;
  }
  button.hidden = false;
  const controller = xr.getController(0);
  view.scene.add(controller);
  const toScene = new THREE.Matrix4();
  const pose = new THREE.Matrix4();
  const [p, q, s] = [new THREE.Vector3(), new THREE.Quaternion(), new THREE.Vector3()];
  button.addEventListener('click', async () => {
    const session = await navigator.xr.requestSession('immersive-vr', { optionalFeatures: ['local-floor'] });
    xr.enabled = true;
    view.root.rotation.x = -Math.PI / 2;
    view.root.position.set(0, TABLE_HEIGHT, -0.4);
    view.root.updateMatrixWorld(true);
    await xr.setSession(session);
    session.addEventListener('end', () => {
      xr.enabled = false;
      view.root.rotation.x = 0;
      view.root.position.set(0, 0, 0);
    });
  });
  // Called each frame while a session runs.
  return () => {
    // A method in three r111, a property later.
    const presenting = typeof xr.isPresenting === 'function' ? xr.isPresenting() : xr.isPresenting;
    if (!presenting) return;
    if (toScene.invert) toScene.copy(view.root.matrixWorld).invert();
    else toScene.getInverse(view.root.matrixWorld);
    pose.multiplyMatrices(toScene, controller.matrixWorld).decompose(p, q, s);
    onPose({ position: p.toArray(), orientation: q.toArray() });
  };
}
