"""temper for Python: read an experiment's results, and temper's seeded random stream.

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
from .results import Results, read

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
    "Results",
    "TABLE_V",
    "coin_episode_seed",
    "coin_policy_seed",
    "read",
    "run_seed",
]
