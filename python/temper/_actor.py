"""One temper actor in this process: ``python -m temper._actor KIND --domain D --rig R
[--config JSON] [--spin-us N]``, as ``temper actor`` runs it (the Python package starts its rigs' processes
this way, so it needs no ``temper`` binary)."""

import argparse
import sys

from . import _native


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m temper._actor")
    p.add_argument("kind")
    p.add_argument("--domain", required=True)
    p.add_argument("--rig", required=True)
    p.add_argument("--config")
    p.add_argument("--spin-us", type=int, default=0)
    a = p.parse_args(argv)
    try:
        _native.run_actor(a.kind, a.domain, a.rig, a.config, a.spin_us)
    except (RuntimeError, ValueError) as e:
        print(f"temper: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
