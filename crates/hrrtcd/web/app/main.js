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

const INPUT_PERIOD_MS = 10;

const view = new SceneView(document.getElementById('view'));
const roadmap = new RoadmapView(view.root);
const hud = new Hud(document.getElementById('hud'));
const mouse = new Mouse6D(view.renderer.domElement, view.camera, view.controls);
let xrPose = null;

// What tests and curious people can read from the console.
const page = { status: null, feedback: null, path: null, scene: null, errors: [], view, roadmap, mouse };
window.hrrtc = page;

let loading = null;
let lastTry = -Infinity;
async function loadScene() {
  lastTry = performance.now();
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

/// A delta or a page: a new generation clears the path with the roadmap.
function takeRoadmap(piece) {
  const before = roadmap.generation;
  const joined = roadmap.take(piece);
  if (roadmap.generation !== before) view.clearPath();
  hud.set('drawn', roadmap.edges);
  return joined;
}

// Catching up by `get_roadmap` pages (PROTOCOL.md section 9), from where the
// view stands until it holds all the deltas have carried. Deltas that join
// on meanwhile are taken too; the pages skip what they gave.
let catching = null;
let lastCatchUp = -Infinity;
async function catchUp() {
  lastCatchUp = performance.now();
  try {
    for (;;) {
      const p = await connection.request('get_roadmap', { first_node: roadmap.held.nodes, first_edge: roadmap.held.edges });
      // A reset or a new scene came in between, or a restarted daemon
      // holds less than this view (a roadmap never shrinks within a
      // generation): from 0 in the daemon's roadmap.
      const shrunk = p.nodes_total < roadmap.held.nodes || p.edges_total < roadmap.held.edges;
      if (p.generation !== roadmap.generation || shrunk) {
        roadmap.clear(p.generation);
        view.clearPath();
        continue;
      }
      takeRoadmap(p);
      if (p.nodes.length === 0 && p.edges.length === 0) break;
    }
  } catch (e) {
    page.errors.push(String(e));
  }
  catching = null;
}

// The deltas this page got, and the span of their `seq`: what it missed.
page.deltas = { received: 0, first: null, last: null };

function onRoadmap(delta) {
  const d = page.deltas;
  // A seq below the last one: the daemon restarted, its roadmap is new.
  const restarted = d.last !== null && delta.seq < d.last;
  if (restarted) roadmap.clear(null);
  // A late delta of a generation this view has left (pages took it past).
  else if (delta.generation !== undefined && roadmap.generation !== null && delta.generation < roadmap.generation) return;
  d.received++;
  if (d.first === null) d.first = delta.seq;
  d.last = delta.seq;
  if (!takeRoadmap(delta) && !catching) catching = catchUp();
}

/// Once the roadmap stops growing (solved, paused), the status says how
/// much it has: a view that lost the last deltas asks for the rest.
function checkRoadmap(status) {
  // A generation the deltas have not shown (its first, empty delta lost).
  if (status.generation !== undefined && status.generation !== roadmap.generation && !catching) {
    catching = catchUp();
    return;
  }
  const still = status.state !== 'running';
  const short = roadmap.held.nodes < status.nodes || roadmap.held.edges < status.edges;
  if (still && short && !catching && performance.now() - lastCatchUp > 1000) catching = catchUp();
}

function onMessage(topic, msg) {
  switch (topic) {
    case 'status':
      page.status = msg;
      hud.status(msg);
      checkRoadmap(msg);
      // A scene that would not load is asked for again every 5 s at most.
      if (msg.scene && (!view.info || view.info.name !== msg.scene) && !loading && performance.now() - lastTry > 5000) {
        loading = loadScene();
      }
      break;
    case 'feedback':
      page.feedback = msg;
      hud.set('mode', msg.mode);
      view.showFeedback(msg);
      break;
    case 'roadmap':
      onRoadmap(msg);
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
  if (!catching) catching = catchUp();
  connection.request('get_path').then((p) => { page.path = p; view.showPath(p); }).catch(() => {});
});
page.connection = connection;

// Say something every 2 s, so the gateway never takes this tab for a silent
// client when its places are full (PROTOCOL.md section 15).
const HEARTBEAT_MS = 2000;
setInterval(() => { if (connection.open) connection.request('get_status').catch(() => {}); }, HEARTBEAT_MS);

// The device states go out from a worker, at their own rate.
const device = new Worker('/app/device.js', { type: 'module' });
// The worker only sends: it asks for no stream.
device.postMessage({ url: `${url}?streams=none` });
page.deviceStates = 0;
device.onmessage = (e) => { page.deviceStates = e.data; };

let last = performance.now();
setInterval(() => {
  const now = performance.now();
  mouse.step((now - last) / 1000);
  last = now;
  if (xrPose) mouse.place(xrPose);
  hud.set('driving', mouse.driving ? 'yes' : 'no');
  if (!view.info) return;
  const pose = mouse.driving ? mouse.pose() : null;
  if (pose) view.showHandle(pose);
  device.postMessage({ pose });
}, INPUT_PERIOD_MS);

let xrFrame = null;
offerXr(document.getElementById('xr'), view, (pose) => {
  xrPose = pose;
  mouse.driving = true;
}).then((f) => { xrFrame = f || null; });

// Frames: at most `?fps=` a second (60 by default). A software renderer
// (no GPU, a remote desktop) spends long on a large roadmap, and a lower
// rate leaves the machine to the planner and the page to its messages.
const fps = Math.min(60, Math.max(1, Number(new URLSearchParams(location.search).get('fps')) || 60));
let nextFrame = 0;
view.renderer.setAnimationLoop(() => {
  if (xrFrame) xrFrame();
  const now = performance.now();
  if (now < nextFrame && !xrPose) return;
  nextFrame = now + 1000 / fps - 2;
  roadmap.flush();
  view.render();
  page.frames = (page.frames || 0) + 1;
});
