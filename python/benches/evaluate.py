"""Speed of the Python layer: `Partition.evaluate` on one theta against the
Rust loop alone, and `evaluate_many` per point against the same Rust loop.

    python python/benches/evaluate.py [PROBLEM.json ...]

For each problem it enumerates the partition, draws 2,000 seeded points of
the box around the parameter set's Chebyshev ball (about half inside the
feasible set), and prints microseconds per point for the Rust loop (locate,
then the law; no Python), for `evaluate` called from a Python loop, and for
`evaluate_many` on the whole batch, each the best of 5 passes. The overhead
is evaluate minus the Rust loop.
"""

import sys
import time
from pathlib import Path

import numpy as np

import empc

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = [
    ROOT.parent / "shared" / "problems" / name
    for name in ["traffic2d-N3.json", "ppopt-gen-x4-t2-m10-s1.json", "rand4x2-s4-N3.json", "ppopt-gen-x6-t3-m15-s2.json"]
]
POINTS = 2000
PASSES = 5


def best_of(f):
    times = []
    for _ in range(PASSES):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return min(times)


def main(paths):
    print(f"{'problem':<28} {'regions':>7} {'inside':>6} {'rust us':>8} {'evaluate us':>11} {'overhead us':>11} {'many us':>8}")
    for path in paths:
        mpqp = empc.Mpqp.from_file(path)
        partition = mpqp.regions()
        info = mpqp.info()["parameter_set"]
        rng = np.random.default_rng(0)
        span = 1.5 * info["chebyshev_radius"]
        thetas = np.array(info["chebyshev_center"]) + rng.uniform(-span, span, size=(POINTS, mpqp.p))
        rows = list(thetas)
        inside = int(np.sum(~np.isnan(partition.evaluate_many(thetas)[:, 0])))
        rust = min(partition._rust_evaluate_seconds(thetas) for _ in range(PASSES))
        evaluate = partition.evaluate
        one = best_of(lambda: [evaluate(t) for t in rows]) / POINTS
        many = best_of(lambda: partition.evaluate_many(thetas)) / POINTS
        print(
            f"{mpqp.name:<28} {len(partition):>7} {inside:>6} {rust * 1e6:>8.2f} {one * 1e6:>11.2f} "
            f"{(one - rust) * 1e6:>11.2f} {many * 1e6:>8.2f}"
        )


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT)
