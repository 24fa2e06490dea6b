"""The example Python Q-learner (examples/python/coin_q_learner.py) on temper/CoinGrasp-v0,
with the built-in learner's seed, Table V's parameters and temper's seeded stream, gives the
same per-episode returns as the built-in S1 learner run by `temper run`: the env is the same
rig, and the package's stream draws what the Rust learner draws."""

import importlib.util

import gymnasium as gym

import temper
from conftest import REPO, temper_run

EXPERIMENT = """
name = "py-q"
kind = "coin"
seed = 7
[coin]
epsilon = [0.3]
seeds = 1
episodes = 40
greedy_episodes = 4
[[rigs]]
id = "rig0"
kind = "sim"
"""


def load_example():
    spec = importlib.util.spec_from_file_location(
        "coin_q_learner", REPO / "examples" / "python" / "coin_q_learner.py"
    )
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_the_python_q_learner_gets_the_built_in_learners_returns(temper_bin, tmp_path):
    journal = temper.read(temper_run(temper_bin, EXPERIMENT, tmp_path)).episodes()
    rust = [(e.phase, e.episode, e.episode_return) for e in journal.itertuples()]
    assert len(rust) == 44
    with gym.make("temper/CoinGrasp-v0") as env:
        python = load_example().run(
            env,
            temper.run_seed(7, 0),
            episodes=40,
            greedy=4,
            epsilon=0.3,
            alpha=temper.TABLE_V["alpha"],
            gamma=temper.TABLE_V["gamma"],
        )
    assert python == rust
