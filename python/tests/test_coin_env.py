"""temper/CoinGrasp-v0 on a simulated rig of its own: Gymnasium's API checker passes, episodes
follow Table I and III, and close(), an exception in user code and SIGINT of the Python
process each leave no process and no shared memory behind."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import temper
from temper import _native


def gone(pids, domain, limit=15.0):
    """True once none of `pids` runs and `domain` has no file in /dev/shm."""
    end = time.monotonic() + limit
    while time.monotonic() < end:
        alive = [p for p in pids if os.path.exists(f"/proc/{p}") and not zombie(p)]
        if not alive and not _native.domain_files(domain):
            return True
        time.sleep(0.05)
    return False


def zombie(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return False


@pytest.fixture(scope="module")
def env():
    e = gym.make("temper/CoinGrasp-v0")
    yield e
    e.close()


def test_the_env_passes_gymnasiums_checker(env):
    check_env(env.unwrapped, skip_render_check=True)


def test_an_episode_follows_table_i_and_iii(env):
    obs, info = env.reset(seed=3)
    assert not info["skipped"]
    assert list(obs["fingers"]) == [0, 0] and obs["coin"][2] > 20.0
    total, steps = 0.0, 0
    while True:
        obs, r, terminated, truncated, info = env.step(2)
        steps += 1
        total += r
        if terminated or truncated:
            break
    assert terminated and info["closed"] == [True, True]
    # Close both, every step −1 (no clamp while closing), then the terminal reward.
    _, bonus = _native.coin_terminal(True, info["ending"] == "closed-coin-there")
    assert total == -steps + bonus
    with pytest.raises(RuntimeError, match="the episode has ended"):
        env.step(0)
    env.reset(seed=3)
    with pytest.raises(ValueError, match="action 3 is not one of Table I's 0, 1, 2"):
        env.unwrapped.step(3)


def test_the_same_seed_gives_the_same_episode(env):
    first = env.reset(seed=11)
    again = env.reset(seed=11)
    assert first[1]["episode_seed"] == again[1]["episode_seed"]
    assert (first[0]["coin"] == again[0]["coin"]).all()
    seeded = env.reset(options={"episode_seed": 42})
    assert seeded[1]["episode_seed"] == 42


def test_close_leaves_no_process_and_no_shared_memory():
    e = gym.make("temper/CoinGrasp-v0")
    rig = e.unwrapped.rig
    pids, domain = rig.pids(), rig.domain
    assert len(pids) == 4 and _native.domain_files(domain)
    e.reset(seed=1)
    e.close()
    assert gone(pids, domain)


def test_an_exception_in_user_code_leaves_nothing_behind():
    with pytest.raises(ZeroDivisionError):
        with gym.make("temper/CoinGrasp-v0") as e:
            rig = e.unwrapped.rig
            pids, domain = rig.pids(), rig.domain
            e.reset(seed=1)
            1 / 0
    assert gone(pids, domain)


def test_sigint_of_the_python_process_leaves_nothing_behind(tmp_path):
    script = textwrap.dedent(
        """
        import sys, time
        import gymnasium as gym
        import temper
        env = gym.make("temper/CoinGrasp-v0")
        env.reset(seed=1)
        rig = env.unwrapped.rig
        print(rig.domain, *rig.pids(), flush=True)
        while True:
            time.sleep(0.1)
        """
    )
    p = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        line = p.stdout.readline().split()
        assert line, p.stderr.read()
        domain, pids = line[0], [int(x) for x in line[1:]]
        p.send_signal(signal.SIGINT)
        p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert gone(pids, domain), _native.domain_files(domain)


def test_a_rig_fault_surfaces_as_an_exception_naming_the_device():
    with gym.make("temper/CoinGrasp-v0", reply_s=1.0) as e:
        rig = e.unwrapped.rig
        e.reset(seed=1)
        # The gripper driver dies: the next step's request has no one to answer it.
        gripper = rig.pids()[1]
        os.kill(gripper, signal.SIGKILL)
        while os.path.exists(f"/proc/{gripper}") and not zombie(gripper):
            time.sleep(0.01)
        with pytest.raises(temper.RigFault, match="gripper"):
            e.step(2)
