"""``temper/CoinGrasp-v0``: S1's coin grasping on a temper rig, as a Gymnasium environment.

Each episode is the built-in S1 learner's (science §4.3, temper's ``CoinLearner``): the scene is
reset from the episode's seed and the camera read; with a coin on the table, the arm goes over
it and the gripper opens. Each step is one of Table I's three actions (0 close finger 1, 1 close
finger 2, 2 close both); its reward is Table III's (−1, and −10 per finger pushed past its closed
limit). When both fingers are closed (terminated) or at the epoch limit (truncated), the arm
moves away, the camera looks again, and Table III's terminal reward is added to that step's;
then the gripper opens. An episode whose camera saw no coin at its start is skipped
(``info["skipped"]``): stepping it ends it at once with reward 0, touching nothing.

The observation: ``fingers``, the two step indices (0–24), and ``coin``, the camera's reading
at the episode's start (x, y, diameter in mm; zeros for no coin).
"""

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import _native
from ..rig import SimRig

#: The reading of no coin.
NO_COIN = np.zeros(3, dtype=np.float32)


class CoinGraspEnv(gym.Env):
    """S1 on a rig: by default a simulated rig of its own, started here and stopped by
    ``close()`` (or at the interpreter's exit). A device that does not answer within
    ``reply_s`` raises :class:`temper.RigFault`, as any device fault does."""

    metadata = {"render_modes": []}

    def __init__(self, epochs=_native.TABLE_V_EPOCHS, rig=None, reply_s=10.0):
        if not (isinstance(epochs, int) and epochs >= 1):
            raise ValueError(f"epochs = {epochs!r} must be a positive integer")
        self.observation_space = spaces.Dict(
            {
                "fingers": spaces.MultiDiscrete([25, 25]),
                "coin": spaces.Box(
                    low=np.array([-1000.0, -1000.0, 0.0], dtype=np.float32),
                    high=np.array([1000.0, 1000.0, 1000.0], dtype=np.float32),
                    dtype=np.float32,
                ),
            }
        )
        self.action_space = spaces.Discrete(3)
        self.epochs = epochs
        self._own = rig is None
        self.rig = rig if rig is not None else SimRig()
        self._links = None
        try:
            self._links = self.rig.links(reply_s=reply_s)
        except BaseException:
            if self._own:
                self.rig.close()
            raise
        self._coin = None
        self._epoch = 0
        self._done = True
        self._fingers = np.zeros(2, dtype=np.int64)
        self._open_ns = 0

    def _obs(self):
        coin = NO_COIN if self._coin is None else np.array(self._coin, dtype=np.float32)
        return {"fingers": self._fingers.copy(), "coin": coin.copy()}

    def _set_fingers(self, f):
        self._fingers = np.array(f["step"], dtype=np.int64)

    def reset(self, *, seed=None, options=None):
        """A new episode. Its scene seed is ``options["episode_seed"]`` (as the built-in
        learner's ``coin_episode_seed``), or else drawn from the env's generator (seeded by
        ``seed``)."""
        super().reset(seed=seed)
        episode_seed = (options or {}).get("episode_seed")
        if episode_seed is None:
            episode_seed = int(self.np_random.integers(0, 2**63 - 1))
        self._links.reset_scene(int(episode_seed))
        coin, malformed = self._links.read_camera()
        self._coin, self._epoch = coin, 0
        info = {"episode_seed": int(episode_seed), "skipped": coin is None,
                "malformed_datagrams": malformed}
        if coin is None:
            self._fingers = np.zeros(2, dtype=np.int64)
            self._done = True
            info["closed"] = [False, False]
            return self._obs(), info
        self._links.arm("over-target", (coin[0], coin[1]))
        f = self._links.open_gripper()
        self._set_fingers(f)
        self._done = False
        self._open_ns = f["device_time_ns"]
        info["closed"] = f["closed"]
        return self._obs(), info

    def step(self, action):
        if self._done:
            if self._coin is None:
                return self._obs(), 0.0, True, False, {"skipped": True}
            raise RuntimeError("the episode has ended: call reset()")
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not one of Table I's 0, 1, 2")
        f = self._links.step(int(action))
        self._set_fingers(f)
        self._epoch += 1
        reward = _native.coin_step_reward(f["clamped"])
        closed = all(f["closed"])
        terminated = closed
        truncated = not closed and self._epoch >= self.epochs
        info = {
            "closed": f["closed"],
            "clamped": f["clamped"],
            # The gripper's clock since the episode's open, s: the journal's grasp time.
            "grasp_time_s": (f["device_time_ns"] - self._open_ns) * 1e-9,
        }
        if terminated or truncated:
            self._links.arm("away", (self._coin[0], self._coin[1]))
            end, malformed = self._links.read_camera()
            ending, bonus = _native.coin_terminal(closed, end is not None)
            reward += bonus
            self._links.open_gripper()
            self._done = True
            info.update(ending=ending, malformed_datagrams=malformed)
        return self._obs(), float(reward), terminated, truncated, info

    def close(self):
        if self._links is not None:
            self._links.close()
            self._links = None
        if self._own and not self.rig.closed:
            self.rig.close()
        super().close()
