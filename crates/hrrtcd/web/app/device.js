// The device loop, in a worker of its own: it publishes the newest pose the
// page gives it as a DeviceState at 100 Hz on its own WebSocket, whatever
// the page's drawing costs, as a haptic device's loop runs apart from its
// display. It holds the device while the page drives.

import { encode } from './msgpack.js';

const PERIOD_MS = 10; // 100 Hz, the low end of the device rates
// While not driving, a control request every 2 s: the gateway closes a
// client that says nothing when it needs the place (PROTOCOL.md section 15).
const HEARTBEAT_MS = 2000;
let heartbeats = 0;
let ws = null;
let pose = null;
let seq = 0;

function connect(url) {
  ws = new WebSocket(url);
  ws.binaryType = 'arraybuffer';
  ws.onclose = () => setTimeout(() => connect(url), 1000);
  ws.onerror = () => {};
}

setInterval(() => {
  if (!pose || !ws || ws.readyState !== WebSocket.OPEN) return;
  // A 6D mouse has no force sensor and no collision response: the part's
  // pose is the handle's, the force zero (PROTOCOL.md section 6).
  const state = { v: 2, frame_id: 'scene', seq: seq++, t: performance.now() / 1000, pose, handle: pose, force: [0, 0, 0], torque: [0, 0, 0], contact: null, delta_p: null };
  ws.send(encode('device', state));
  postMessage(seq);
}, PERIOD_MS);

setInterval(() => {
  if (pose || !ws || ws.readyState !== WebSocket.OPEN) return;
  ws.send(encode('control', { v: 2, id: ++heartbeats, cmd: 'get_status' }));
}, HEARTBEAT_MS);

onmessage = (e) => {
  if (e.data.url && !ws) connect(e.data.url);
  pose = e.data.pose === undefined ? pose : e.data.pose;
};
