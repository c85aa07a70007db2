"""empc against PPOPT on the shared problems: region counts and enumeration
wall time side by side, from one run (needs `pip install ppopt`).

    python python/benches/ppopt_compare.py [PROBLEM.json ...]

Each problem goes to PPOPT through `empc.to_ppopt` and comes back through
`empc.from_ppopt`, so that both tools solve the same program (PPOPT's
constructor scales rows and drops redundant ones). PPOPT runs its `graph`
algorithm on one process, empc its graph exploration on one thread. The
columns: empc's regions and seconds, PPOPT's raw region count, its distinct
full-dimensional regions (`Partition.compare`), its seconds, and the regions
only one of them found. The file's `truth` count is printed beside them.
"""

import sys
import time
from pathlib import Path

import empc

ROOT = Path(__file__).resolve().parents[2]
NAMES = [
    "traffic2d-N1", "traffic2d-N2", "traffic2d-N3", "traffic2d-N4", "ppopt-factory",
    "ppopt-portfolio8", "ppopt-gen-x4-t2-m10-s1", "dblint-N5", "dblint-N10",
    "rand4x2-s4-N2", "rand4x2-s4-N3", "ppopt-gen-x6-t3-m15-s2",
]


def main(paths):
    from ppopt.mp_solvers.solve_mpqp import mpqp_algorithm, solve_mpqp

    print(f"{'problem':<26} {'truth':>5} | {'empc':>5} {'s':>8} | {'ppopt':>5} {'distinct':>8} {'s':>8} | {'only empc':>9} {'only ppopt':>10}")
    for path in paths:
        original = empc.Mpqp.from_file(path)
        program = empc.to_ppopt(original)
        mpqp = empc.from_ppopt(program, name=original.name)
        start = time.perf_counter()
        partition = mpqp.regions()
        ours = time.perf_counter() - start
        start = time.perf_counter()
        solution = solve_mpqp(program, mpqp_algorithm.graph)
        theirs = time.perf_counter() - start
        c = partition.compare(solution)
        truth = (original.truth or {}).get("regions", "-")
        print(
            f"{original.name:<26} {truth:>5} | {len(partition):>5} {ours:>8.4f} | {c['ppopt_regions']:>5} "
            f"{c['ppopt_distinct']:>8} {theirs:>8.4f} | {len(c['only_empc']):>9} {len(c['only_ppopt']):>10}"
        )


if __name__ == "__main__":
    main(sys.argv[1:] or [ROOT.parent / "shared" / "problems" / f"{n}.json" for n in NAMES])
