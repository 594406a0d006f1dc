#!/usr/bin/env python3
"""Checks proto/fixtures with a generic MessagePack reader: every golden
.msgpack file must read as exactly its .json twin (same keys, same values,
integers as integers and reals as reals). An implementation of the hrrtc
protocol in another language can run the same check with its own reader.

Usage: python3 proto/check_fixtures.py   (needs `pip install msgpack`)
"""

import json
import pathlib
import sys

import msgpack

FIXTURES = pathlib.Path(__file__).resolve().parent / "fixtures"
# The protocol version of the fixtures (PROTOCOL.md, section 3).
VERSION = 2


def same(a, b, where):
    """Equal values of equal JSON kinds; returns a list of differences."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{where}: keys {sorted(a)} != {sorted(b)}"]
        return [d for k in a for d in same(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} elements != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in same(x, y, f"{where}[{i}]")]
    if type(a) is not type(b) or a != b:
        return [f"{where}: {a!r} != {b!r}"]
    return []


def main():
    names = sorted(p.stem for p in FIXTURES.glob("*.msgpack"))
    failures = []
    for name in names:
        payload = (FIXTURES / f"{name}.msgpack").read_bytes()
        decoded = msgpack.unpackb(payload, raw=False, strict_map_key=True)
        twin = json.loads((FIXTURES / f"{name}.json").read_text())
        failures += same(decoded, twin, name)
        if not isinstance(decoded, dict) or decoded.get("v") != VERSION:
            failures.append(f"{name}: not a map with v = {VERSION}")
    for failure in failures:
        print(failure)
    print(f"{len(names) * (not failures)} passed, {len(failures)} failed")
    return 1 if failures or not names else 0


if __name__ == "__main__":
    sys.exit(main())
