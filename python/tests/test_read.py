"""temper.read on the output of a real `temper run`: the journal's episodes as a DataFrame,
with the seeds the package derives, and the summary; bad folders are refused by name."""

import pandas as pd
import pytest

import temper
from conftest import temper_run

EXPERIMENT = """
name = "py-read"
kind = "coin"
seed = 7
[coin]
epsilon = [0.3, 1.0]
seeds = 2
episodes = 6
greedy_episodes = 2
[[rigs]]
id = "rig0"
kind = "sim"
"""


@pytest.fixture(scope="module")
def out(temper_bin, tmp_path_factory):
    return temper_run(temper_bin, EXPERIMENT, tmp_path_factory.mktemp("read"))


def test_episodes_are_every_journaled_episode_with_the_seeds_the_package_derives(out):
    r = temper.read(out)
    episodes = r.episodes()
    # 2 ε × 2 seeds × (6 training + 2 greedy) episodes.
    assert len(episodes) == 32
    assert {"run_id", "episode", "phase", "seed", "episode_return", "ending"} <= set(episodes)
    started = {e["run_id"]: e["seed_index"] for e in r.events("run-started")}
    assert len(started) == 4
    for row in episodes.itertuples():
        run_seed = temper.run_seed(7, started[row.run_id])
        assert row.seed == temper.coin_episode_seed(run_seed, row.phase, row.episode)


def test_the_summary_is_the_runs_coin_summary(out):
    s = temper.read(out).summary()
    expected = pd.read_csv(out / "coin_summary.csv").assign(problem="coin")
    pd.testing.assert_frame_equal(s, expected)
    assert len(s) == 4


def test_a_torn_last_line_is_left_out_and_a_bad_line_is_named(out, tmp_path):
    copy = tmp_path / "copy"
    copy.mkdir()
    text = (out / "journal.jsonl").read_text()
    (copy / "journal.jsonl").write_text(text + '{"event":"episode","run_')
    assert len(temper.read(copy).episodes()) == 32
    (copy / "journal.jsonl").write_text(text + "not json\n")
    with pytest.raises(ValueError, match=r"journal.jsonl:\d+: not a journal event"):
        temper.read(copy).events()
    with pytest.raises(FileNotFoundError, match="has no summary yet"):
        temper.read(copy).summary()


def test_a_folder_that_is_no_run_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="is not the output of `temper run`"):
        temper.read(tmp_path)
