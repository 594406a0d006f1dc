// The WebSocket to the daemon's gateway (PROTOCOL.md section 15). Each
// message is a topic then a protocol message, both MessagePack. Streams
// arrive as they are published; control requests are matched to their
// replies by `id`. A lost connection is opened again, once a second.

import { encode, decodeAll } from './msgpack.js';

export const PROTOCOL_VERSION = 2;
const REQUEST_TIMEOUT_MS = 3000;

export class Connection {
  constructor(url, onMessage, onLink) {
    this.url = url;
    this.onMessage = onMessage;
    this.onLink = onLink;
    this.nextId = 1;
    this.waiting = new Map();
    this.open = false;
    this.connect();
  }

  connect() {
    const ws = new WebSocket(this.url);
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => { this.open = true; this.onLink(true); };
    ws.onclose = () => {
      this.open = false;
      this.onLink(false);
      for (const [, w] of this.waiting) w.reject(new Error('connection lost'));
      this.waiting.clear();
      setTimeout(() => this.connect(), 1000);
    };
    ws.onerror = () => {};
    ws.onmessage = (e) => {
      let topic, msg;
      try {
        [topic, msg] = decodeAll(new Uint8Array(e.data));
      } catch (err) {
        console.warn('hrrtc: undecodable message', err);
        return;
      }
      if (topic === 'reply') {
        const w = this.waiting.get(msg.id);
        if (w) { this.waiting.delete(msg.id); w.resolve(msg); }
        return;
      }
      this.onMessage(topic, msg);
    };
    this.ws = ws;
  }

  send(topic, msg) {
    if (!this.open) return false;
    this.ws.send(encode(topic, { v: PROTOCOL_VERSION, ...msg }));
    return true;
  }

  /// The reply to `cmd` with `args`: its result, or an error with the
  /// daemon's code and message.
  request(cmd, args = {}) {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      if (!this.send('control', { id, cmd, ...args })) {
        reject(new Error('not connected'));
        return;
      }
      const timer = setTimeout(() => {
        this.waiting.delete(id);
        reject(new Error(`${cmd}: no reply`));
      }, REQUEST_TIMEOUT_MS);
      this.waiting.set(id, {
        resolve: (reply) => {
          clearTimeout(timer);
          if (reply.ok) resolve(reply.result);
          else reject(Object.assign(new Error(`${cmd}: ${reply.error.code}: ${reply.error.message}`), { code: reply.error.code }));
        },
        reject: (e) => { clearTimeout(timer); reject(e); },
      });
    });
  }
}
