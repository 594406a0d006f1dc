// MessagePack, as much as the hrrtc protocol uses: maps with string keys,
// arrays, strings, integers, float 32 and 64, booleans and nil. JavaScript
// has one number type, so the encoder writes the protocol's integer fields
// (INTEGER_KEYS) as integers and every other number as float 64, as
// PROTOCOL.md section 2 asks of senders.
// `decodeAll` reads values laid back to back, as a gateway message is: the
// topic, then the message.

const utf8 = new TextEncoder();

/// The protocol's u16 and u64 fields; a number anywhere else is a real.
const INTEGER_KEYS = new Set(['v', 'seq', 'id', 'first', 'mesh', 'chunk', 'device_seq', 'first_node', 'first_edge', 'generation']);
const fromUtf8 = new TextDecoder('utf-8', { fatal: true });

class Writer {
  constructor() {
    this.buf = new Uint8Array(256);
    this.view = new DataView(this.buf.buffer);
    this.len = 0;
  }
  room(n) {
    if (this.len + n <= this.buf.length) return;
    const bigger = new Uint8Array(Math.max(2 * this.buf.length, this.len + n));
    bigger.set(this.buf.subarray(0, this.len));
    this.buf = bigger;
    this.view = new DataView(bigger.buffer);
  }
  byte(b) { this.room(1); this.buf[this.len++] = b; }
  u16(x) { this.room(2); this.view.setUint16(this.len, x); this.len += 2; }
  u32(x) { this.room(4); this.view.setUint32(this.len, x); this.len += 4; }
  bytes(b) { this.room(b.length); this.buf.set(b, this.len); this.len += b.length; }
  head(small, smallMax, codes, n) {
    if (n <= smallMax) this.byte(small | n);
    else if (codes[0] !== undefined && n < 256) { this.byte(codes[0]); this.byte(n); }
    else if (n < 65536) { this.byte(codes[1]); this.u16(n); }
    else { this.byte(codes[2]); this.u32(n); }
  }
  value(v, integer = false) {
    if (v === null || v === undefined) this.byte(0xc0);
    else if (v === true) this.byte(0xc3);
    else if (v === false) this.byte(0xc2);
    else if (typeof v === 'number') {
      if (integer) this.number(v);
      else this.float(v);
    }
    else if (typeof v === 'string') {
      const b = utf8.encode(v);
      this.head(0xa0, 31, [0xd9, 0xda, 0xdb], b.length);
      this.bytes(b);
    } else if (Array.isArray(v)) {
      this.head(0x90, 15, [undefined, 0xdc, 0xdd], v.length);
      for (const x of v) this.value(x, integer);
    } else {
      const keys = Object.keys(v).filter((k) => v[k] !== undefined);
      this.head(0x80, 15, [undefined, 0xde, 0xdf], keys.length);
      for (const k of keys) { this.value(k); this.value(v[k], INTEGER_KEYS.has(k)); }
    }
  }
  number(x) {
    if (Number.isInteger(x) && x >= 0 && x <= Number.MAX_SAFE_INTEGER) {
      if (x < 128) this.byte(x);
      else if (x < 256) { this.byte(0xcc); this.byte(x); }
      else if (x < 65536) { this.byte(0xcd); this.u16(x); }
      else if (x < 2 ** 32) { this.byte(0xce); this.u32(x); }
      else { this.byte(0xcf); this.u32(Math.floor(x / 2 ** 32)); this.u32(x >>> 0); }
    } else if (Number.isInteger(x) && x < 0 && x >= -(2 ** 31)) {
      if (x >= -32) this.byte(x & 0xff);
      else { this.byte(0xd2); this.room(4); this.view.setInt32(this.len, x); this.len += 4; }
    } else {
      this.float(x);
    }
  }
  float(x) {
    this.byte(0xcb); this.room(8); this.view.setFloat64(this.len, x); this.len += 8;
  }
}

/// The MessagePack encoding of `values`, back to back.
export function encode(...values) {
  const w = new Writer();
  for (const v of values) w.value(v);
  return w.buf.slice(0, w.len);
}

class Reader {
  constructor(bytes) {
    this.buf = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.at = 0;
  }
  need(n) { if (this.at + n > this.buf.length) throw new Error('msgpack: truncated'); }
  u8() { this.need(1); return this.buf[this.at++]; }
  u16() { this.need(2); const x = this.view.getUint16(this.at); this.at += 2; return x; }
  u32() { this.need(4); const x = this.view.getUint32(this.at); this.at += 4; return x; }
  str(n) { this.need(n); const s = fromUtf8.decode(this.buf.subarray(this.at, this.at + n)); this.at += n; return s; }
  // Every element takes at least a byte: a count beyond the bytes left is
  // a lie, refused before anything is allocated for it.
  count(n, perElement) { if (n * perElement > this.buf.length - this.at) throw new Error('msgpack: truncated'); return n; }
  array(n, depth) {
    const a = [];
    for (let i = 0, len = this.count(n, 1); i < len; i++) a.push(this.value(depth));
    return a;
  }
  // Maps from the network have no prototype, so a key named __proto__ (or
  // constructor) is a key like any other and cannot reach Object.prototype;
  // the protocol's keys are strings, and any other key is refused.
  map(n, depth) {
    const m = Object.create(null);
    for (let i = 0, len = this.count(n, 2); i < len; i++) {
      const k = this.value(depth);
      if (typeof k !== 'string') throw new Error('msgpack: a map key that is not a string');
      m[k] = this.value(depth);
    }
    return m;
  }
  value(depth = 0) {
    if (depth > 32) throw new Error('msgpack: nested too deep');
    const b = this.u8();
    if (b < 0x80) return b;
    if (b >= 0xe0) return b - 256;
    if ((b & 0xf0) === 0x80) return this.map(b & 0x0f, depth + 1);
    if ((b & 0xf0) === 0x90) return this.array(b & 0x0f, depth + 1);
    if ((b & 0xe0) === 0xa0) return this.str(b & 0x1f);
    let x;
    switch (b) {
      case 0xc0: return null;
      case 0xc2: return false;
      case 0xc3: return true;
      case 0xc4: { const n = this.u8(); this.need(n); x = this.buf.slice(this.at, this.at + n); this.at += n; return x; }
      case 0xca: this.need(4); x = this.view.getFloat32(this.at); this.at += 4; return x;
      case 0xcb: this.need(8); x = this.view.getFloat64(this.at); this.at += 8; return x;
      case 0xcc: return this.u8();
      case 0xcd: return this.u16();
      case 0xce: return this.u32();
      case 0xcf: { const hi = this.u32(); return hi * 2 ** 32 + this.u32(); }
      case 0xd0: x = this.u8(); return x > 127 ? x - 256 : x;
      case 0xd1: this.need(2); x = this.view.getInt16(this.at); this.at += 2; return x;
      case 0xd2: this.need(4); x = this.view.getInt32(this.at); this.at += 4; return x;
      case 0xd3: { this.need(8); const hi = this.view.getInt32(this.at); const lo = this.view.getUint32(this.at + 4); this.at += 8; return hi * 2 ** 32 + lo; }
      case 0xd9: return this.str(this.u8());
      case 0xda: return this.str(this.u16());
      case 0xdb: return this.str(this.u32());
      case 0xdc: return this.array(this.u16(), depth + 1);
      case 0xdd: return this.array(this.u32(), depth + 1);
      case 0xde: return this.map(this.u16(), depth + 1);
      case 0xdf: return this.map(this.u32(), depth + 1);
      default: throw new Error(`msgpack: unsupported byte 0x${b.toString(16)}`);
    }
  }
}

/// Every value in `bytes`, in order.
export function decodeAll(bytes) {
  const r = new Reader(bytes);
  const out = [];
  while (r.at < bytes.length) out.push(r.value());
  return out;
}
