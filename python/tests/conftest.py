"""Where the tests find the `temper` binary: $TEMPER_BIN, or the workspace's debug build."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def temper_bin():
    path = os.environ.get("TEMPER_BIN") or str(REPO / "target" / "debug" / "temper")
    if not os.access(path, os.X_OK):
        pytest.fail(f"no temper binary at {path}: build it (cargo build) or set TEMPER_BIN")
    return path
