"""The paper's 2D traffic example (Zou, Lu and Li, Section 2.3) in a few lines.

Builds the mpQP (horizon 3, soft state constraints), enumerates its critical
regions, runs four signal cycles of the closed loop with the paper's three
controllers (MPC: a cold start per cycle; MPC-oass: the online active set
strategy from the previous optimum; MPC-ours: the same homotopy cut into
n_s = 6 sample intervals) and writes the partition picture with the OASS
paths over it.

    python python/examples/traffic2d.py [OUTPUT.svg]
"""

import sys

import numpy as np

import empc

mpqp = empc.example("traffic2d", horizon=3, soft=True)
partition = mpqp.regions()
print(f"{mpqp.name}: {len(partition)} regions in {partition.stats['seconds']:.4f} s")
mpc, oass, ours = empc.OnlineSolver(mpqp), empc.OnlineSolver(mpqp), empc.OnlineSolver(mpqp, n_intervals=6)
x, traces = np.array([120.0, 90.0]), []
for cycle in range(1, 5):
    mpc.reset()  # MPC solves every cycle from scratch
    solutions = [solver.solve(x) for solver in (mpc, oass, ours)]
    u = solutions[1].z[:2]  # green times of this cycle (s)
    assert all(np.allclose(s.z, solutions[0].z, atol=1e-6) for s in solutions)
    assert np.allclose(partition.evaluate(x), solutions[0].z, atol=1e-6)
    changes = " / ".join(str(s.changes) for s in solutions)
    print(f"cycle {cycle}: x = {np.round(x, 1)}, u = {np.round(u, 2)}, changes MPC / OASS / ours = {changes}")
    traces += solutions[1].traces
    x = x - 0.48 * u + 38.0  # store-and-forward: x(k+1) = x(k) + B u(k) + d
output = sys.argv[1] if len(sys.argv) > 1 else "traffic2d.svg"
with open(output, "w") as out:
    out.write(partition.plot(traces=traces, title="traffic2d, N = 3, soft: four cycles of OASS"))
print(f"wrote {output}")
