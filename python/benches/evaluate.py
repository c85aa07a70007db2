"""Speed of the Python layer: `Partition.evaluate` on one theta against the
Rust loop alone, and `evaluate_many` per point against the same Rust loop.

    python python/benches/evaluate.py [PROBLEM.json ...]

For each problem it enumerates the partition, draws 2,000 seeded points of
the box around the feasible parameter set's Chebyshev ball (most inside the
feasible set), and prints microseconds per point for the Rust loop (locate,
then the law; no Python), for `evaluate` called from a Python loop, and for
`evaluate_many` on batches. Each figure is the sum over chunks of 100 points
of the best of 7 wall-clock passes over the chunk: short passes often run
without being preempted, so the figure stays near the idle machine's even
when other processes share the cores. The overhead
is evaluate minus the Rust loop. The first row, an unconstrained QP whose
partition is one region, bounds the overhead of the Python layer best: its
Rust loop costs next to nothing, so the noise of a busy machine cannot hide
the call overhead in the difference of two large numbers.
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
CHUNK = 100
PASSES = 7


def best_of(f):
    times = []
    for _ in range(PASSES):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return min(times)


def per_point(thetas, run):
    """Seconds per point: the best pass per chunk, summed over the chunks."""
    chunks = [thetas[i : i + CHUNK] for i in range(0, len(thetas), CHUNK)]
    return sum(run(chunk) for chunk in chunks) / len(thetas)


def one_region():
    """min 1/2 |z|^2 + theta'z over theta in [-1, 1]^2, no constraints: one region."""
    eye = np.eye(2)
    return empc.Mpqp(eye, np.zeros(2), eye, np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)),
                     np.vstack([eye, -eye]), np.ones(4), name="one-region")


def main(paths):
    print(f"{'problem':<28} {'regions':>7} {'inside':>6} {'rust us':>8} {'evaluate us':>11} {'overhead us':>11} {'many us':>8}")
    for path in [None] + list(paths):
        mpqp = one_region() if path is None else empc.Mpqp.from_file(path)
        partition = mpqp.regions()
        info = mpqp.info()["feasible_parameter_set"]
        rng = np.random.default_rng(0)
        span = 1.5 * info["chebyshev_radius"]
        thetas = np.array(info["chebyshev_center"]) + rng.uniform(-span, span, size=(POINTS, mpqp.p))
        inside = int(np.sum(~np.isnan(partition.evaluate_many(thetas)[:, 0])))
        evaluate = partition.evaluate
        # The Rust loop times itself (no Python inside); per chunk, per point.
        rust = per_point(thetas, lambda c: min(partition._rust_evaluate_seconds(c) for _ in range(PASSES)) * len(c))
        one = per_point(thetas, lambda c: (lambda rows: best_of(lambda: [evaluate(t) for t in rows]))(list(c)))
        many = per_point(thetas, lambda c: best_of(lambda: partition.evaluate_many(c)))
        print(
            f"{mpqp.name:<28} {len(partition):>7} {inside:>6} {rust * 1e6:>8.2f} {one * 1e6:>11.2f} "
            f"{(one - rust) * 1e6:>11.2f} {many * 1e6:>8.2f}"
        )


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT)
