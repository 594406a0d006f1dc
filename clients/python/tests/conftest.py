"""Where the tests find the repository's files and binaries: the package
lives in clients/python of the hrrtc repository. The daemon tests need
hrrtcd ($HRRTCD, or target/release/hrrtcd) and the demo test hrrtc
($HRRTC_BIN, or target/release/hrrtc): `cargo build --release` first, or
run them from `cargo test` (tests/python_client.rs sets both)."""

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


def binary(env, name):
    path = os.path.abspath(os.environ.get(env) or str(REPO / "target" / "release" / name))
    if not os.access(path, os.X_OK):
        pytest.fail(f"no {name} at {path}: build it (cargo build --release) or set ${env}")
    return path


@pytest.fixture
def hrrtcd():
    return binary("HRRTCD", "hrrtcd")


@pytest.fixture
def hrrtc_bin():
    return binary("HRRTC_BIN", "hrrtc")


@pytest.fixture
def repo():
    return REPO
