"""Where the tests find the `temper` binary ($TEMPER_BIN, or the workspace's debug build), and
`temper run` of an experiment's text."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def temper_bin():
    path = os.environ.get("TEMPER_BIN") or str(REPO / "target" / "debug" / "temper")
    if not os.access(path, os.X_OK):
        pytest.fail(f"no temper binary at {path}: build it (cargo build) or set TEMPER_BIN")
    return path


def temper_run(temper_bin, text, dir):
    """`temper run` of the experiment `text` in `dir`; returns its output folder."""
    exp = dir / "exp.toml"
    exp.write_text(text)
    out = dir / "out"
    subprocess.run(
        [temper_bin, "run", str(exp), "--out", str(out)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    return out
