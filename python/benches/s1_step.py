"""An S1 step from Python against the same step from Rust, on one simulated rig, in one run
(``python python/benches/s1_step.py [--steps 20000]``).

Both loops drive the same rig through the same links: ``temper._native.CoinRig.step`` called
from Python (what ``temper/CoinGrasp-v0``'s step costs, less its bookkeeping), and
``CoinRig.time_steps``, the same requests made in a Rust loop as the built-in learner makes
them. Alternating blocks, so both see the same machine; p50/p99/p99.9/max in µs and the ratio.
"""

import argparse
import platform
import time

from temper.rig import SimRig


def pct(sorted_ns, q):
    return sorted_ns[min(len(sorted_ns) - 1, int(q * len(sorted_ns)))] / 1000.0


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=20000)
    a = p.parse_args()
    block = 1000
    with SimRig() as rig:
        links = rig.links()
        links.reset_scene(1)
        for _ in range(block):  # warm up
            links.step(2)
        py, rust = [], []
        for _ in range(max(1, a.steps // block)):
            for _ in range(block):
                t = time.perf_counter_ns()
                links.step(2)
                py.append(time.perf_counter_ns() - t)
            rust.extend(links.time_steps(block, 2))
        links.close()
    py.sort()
    rust.sort()
    print(f"S1 step, {len(py)} each, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}")
    print("| from | p50 | p99 | p99.9 | max |\n|---|---:|---:|---:|---:|")
    for name, v in (("Rust loop (baseline)", rust), ("Python loop", py)):
        print(f"| {name} | {pct(v, .5):.1f} | {pct(v, .99):.1f} | {pct(v, .999):.1f} | "
              f"{v[-1] / 1000:.1f} |")
    print(f"ratio p50 ×{pct(py, .5) / pct(rust, .5):.2f}, p99 ×{pct(py, .99) / pct(rust, .99):.2f}")


if __name__ == "__main__":
    main()
