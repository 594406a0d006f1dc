// The hrrtc viewer: connects to the daemon's gateway, draws its scene,
// roadmap, path and contact, shows its status, and lets the person drive
// the part as a 6D mouse (or an XR controller). Every piece speaks
// proto/PROTOCOL.md: nothing here is private to this page.

import { Connection } from './connection.js';
import { SceneView } from './scene.js';
import { RoadmapView } from './roadmap.js';
import { Hud } from './hud.js';
import { Mouse6D } from './input.js';
import { offerXr } from './xr.js';

const DEVICE_PERIOD_MS = 10; // 100 Hz, the low end of the device rates

const view = new SceneView(document.getElementById('view'));
const roadmap = new RoadmapView(view.root);
const hud = new Hud(document.getElementById('hud'));
const mouse = new Mouse6D(view.renderer.domElement, view.camera, view.controls);
let xrPose = null;

// What tests and curious people can read from the console.
const page = { status: null, feedback: null, path: null, scene: null, errors: [], roadmap, mouse };
window.hrrtc = page;

let loading = null;
async function loadScene() {
  try {
    page.scene = await view.load(connection);
    mouse.place(view.info.start);
    hud.set('scene', view.info.name);
  } catch (e) {
    if (e.code !== 'no_scene') page.errors.push(String(e));
    page.scene = null;
  }
  loading = null;
}

function onMessage(topic, msg) {
  switch (topic) {
    case 'status':
      page.status = msg;
      hud.status(msg);
      if (msg.scene && (!view.info || view.info.name !== msg.scene) && !loading) loading = loadScene();
      break;
    case 'feedback':
      page.feedback = msg;
      hud.set('mode', msg.mode);
      view.showFeedback(msg);
      break;
    case 'roadmap':
      if (msg.first_node === 0) view.clearPath();
      roadmap.onDelta(msg);
      hud.set('drawn', roadmap.edges);
      break;
    case 'path':
      page.path = msg;
      view.showPath(msg);
      break;
    default:
      break;
  }
}

const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`;
const connection = new Connection(url, onMessage, async (up) => {
  hud.set('link-page', up ? 'up' : 'down');
  if (!up) return;
  // A page that joins late asks for what it missed.
  loading = loadScene();
  await loading;
  connection.request('get_path').then((p) => { page.path = p; view.showPath(p); }).catch(() => {});
});
page.connection = connection;

let last = performance.now();
setInterval(() => {
  const now = performance.now();
  mouse.step((now - last) / 1000, false);
  last = now;
  if (xrPose) mouse.place(xrPose);
  hud.set('driving', mouse.driving ? 'yes' : 'no');
  if (!mouse.driving || !view.info) return;
  view.showHandle(mouse.pose());
  connection.send('device', mouse.deviceState());
}, DEVICE_PERIOD_MS);

let xrFrame = null;
offerXr(document.getElementById('xr'), view, (pose) => {
  xrPose = pose;
  mouse.driving = true;
}).then((f) => { xrFrame = f || null; });

view.renderer.setAnimationLoop(() => {
  if (xrFrame) xrFrame();
  roadmap.flush();
  view.render();
});
