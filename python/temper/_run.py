"""An experiment run by the orchestrator in this process: ``python -m temper._run EXPERIMENT
--out DIR [--resume]``, as ``temper run`` runs it, its actors started as
``python -m temper._actor`` (so the package needs no ``temper`` binary). Exit status: 0
complete, 1 failed, 2 an experiment that cannot run, 130 interrupted."""

import argparse
import json
import os
import signal
import sys

from . import _native


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m temper._run")
    p.add_argument("experiment")
    p.add_argument("--out", required=True)
    p.add_argument("--resume", action="store_true")
    a = p.parse_args(argv)
    os.environ["TEMPER_ACTOR_COMMAND"] = json.dumps([sys.executable, "-m", "temper._actor"])
    # The orchestrator takes SIGINT itself (it stops every process and keeps the journal).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return _native.run_experiment(a.experiment, a.out, a.resume)
    except RuntimeError as e:
        print(f"temper: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
