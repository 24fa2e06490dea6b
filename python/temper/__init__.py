"""temper for Python: read an experiment's results, and temper's seeded random stream.

- ``gymnasium.make("temper/CoinGrasp-v0")``: S1 on a simulated rig of its own (its processes,
  its own domain), stopped by ``close()``; ``temper.RigFault`` names a rig's fault.
- ``temper.submit(experiment)``: runs an experiment, returning a handle that streams its
  records, cancels it and gives its result; ``temper.resume(out)`` goes on with one.
- ``temper.read(dir)``: the results of ``temper run`` in ``dir`` (its journal and summaries) as
  pandas DataFrames, with no server needed.
- ``temper.PolicyRng(seed)``: temper's seeded, portable random stream, drawing as the built-in
  learners draw (``random()`` for an epsilon test, ``below(n)`` for a uniform choice).
- ``temper.run_seed``, ``temper.coin_policy_seed``, ``temper.coin_episode_seed``: the seeds,
  as the orchestrator and the built-in S1 learner derive them; ``temper.TABLE_V``: S1's
  parameters.
"""

from ._native import (
    PROTOCOL_VERSION,
    PolicyRng,
    coin_episode_seed,
    coin_policy_seed,
    run_seed,
)
from . import _native
from ._native import RigFault
from .experiments import Handle, Result, resume, submit
from .results import Results, read

try:
    import gymnasium as _gym
except ImportError:  # the environments need Gymnasium; reading results does not
    _gym = None
else:
    _gym.register(id="temper/CoinGrasp-v0", entry_point="temper.envs.coin:CoinGraspEnv")

#: S1's Table V parameters, as the built-in learner's defaults.
TABLE_V = {
    "episodes": _native.TABLE_V_EPISODES,
    "epochs": _native.TABLE_V_EPOCHS,
    "alpha": _native.TABLE_V_ALPHA,
    "gamma": _native.TABLE_V_GAMMA,
    "epsilon": _native.TABLE_V_EPSILON,
}

__all__ = [
    "PROTOCOL_VERSION",
    "PolicyRng",
    "Handle",
    "Result",
    "Results",
    "RigFault",
    "TABLE_V",
    "coin_episode_seed",
    "coin_policy_seed",
    "read",
    "resume",
    "run_seed",
    "submit",
]
