"""Experiments driven from Python: handle.stream() delivers every record exactly once in journal
order; cancel() stops the experiment cleanly (no process, no shared memory) and resume goes on
to the same results as an uninterrupted run; a failure is its own state, with its reason."""

import os
import time

import pytest

import temper
from conftest import temper_run
from temper import _native

EXPERIMENT = """
name = "py-submit"
kind = "coin"
seed = 7
[coin]
epsilon = [0.3, 1.0]
seeds = 2
episodes = {episodes}
greedy_episodes = 2
[[rigs]]
id = "rig0"
kind = "sim"
"""


def processes_of(domain):
    """Pids of the processes whose command line names `domain`."""
    pids = []
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/cmdline", "rb") as f:
                    if domain.encode() in f.read():
                        pids.append(int(p))
            except OSError:
                pass
    return pids


def test_stream_delivers_every_record_exactly_once_in_journal_order(tmp_path):
    with temper.submit(EXPERIMENT.format(episodes=20), out=tmp_path / "out") as h:
        streamed = list(h.stream())
        r = h.result()
    assert r.state == "finished", r
    journal = temper.read(tmp_path / "out").events()
    assert streamed == journal
    assert sum(e["event"] == "episode" for e in streamed) == 4 * 22
    assert streamed[0]["event"] == "experiment-started"
    assert streamed[-1]["event"] == journal[-1]["event"]


def test_cancel_stops_cleanly_and_resume_goes_on_to_the_same_results(temper_bin, tmp_path):
    text = EXPERIMENT.format(episodes=300)
    reference = temper_run(temper_bin, text, tmp_path)
    out = tmp_path / "submitted"
    h = temper.submit(text, out=out)
    domain = f"temper_{h.pid}_e0_"
    episodes = 0
    for e in h.stream():
        episodes += e["event"] == "episode"
        if episodes == 30:
            break
    r = h.cancel()
    assert r.state == "cancelled" and r.returncode == 130, r
    end = time.monotonic() + 15
    while (processes_of(domain) or _native.domain_files(domain)) and time.monotonic() < end:
        time.sleep(0.05)
    assert processes_of(domain) == []
    assert _native.domain_files(domain) == []
    kept = temper.read(out).episodes()
    assert 30 <= len(kept) < 4 * 302
    with temper.resume(out) as again:
        assert again.result().state == "finished"
    assert (out / "coin_summary.csv").read_bytes() == (reference / "coin_summary.csv").read_bytes()


def test_a_failure_is_its_own_state_with_its_reason(tmp_path):
    bad = EXPERIMENT.format(episodes=5).replace("episodes = 5", "episodez = 5")
    with temper.submit(bad, out=tmp_path / "out") as h:
        r = h.result(timeout_s=60)
    assert r.state == "failed" and r.returncode == 2, r
    assert "episodez" in r.reason, r.reason


def test_a_handle_cancels_at_the_end_of_its_block(tmp_path):
    with temper.submit(EXPERIMENT.format(episodes=500), out=tmp_path / "out") as h:
        next(h.stream())
    assert not h.running()
    assert h.result().state == "cancelled"
    with pytest.raises(TypeError, match="neither an experiment file nor TOML text"):
        temper.submit(42)
    with pytest.raises(TypeError, match="neither an experiment file nor TOML text"):
        temper.submit(tmp_path / "missing.toml")
