"""The paper's 2D traffic example (Zou, Lu and Li, Section 2.3) in a few lines.

Builds the mpQP (horizon 3, soft state constraints), enumerates its critical
regions, runs four signal cycles of the closed loop (arrivals 1.3, 0.7, 1.2
and 0.9 times the printed 38 vehicles a cycle, as `empc demo --formulation soft3`) with the paper's three
controllers (MPC: a cold start per cycle; MPC-oass: the online active set
strategy from the previous optimum; real-time (n_s intervals), the paper's
"MPC-ours": the same homotopy cut into n_s = 6 sample intervals) and writes the partition picture with the OASS
paths over it.

    python python/examples/traffic2d.py [OUTPUT.svg]
"""

import sys

import numpy as np

import empc

mpqp = empc.example("traffic2d", horizon=3, soft=True)
partition = mpqp.regions()
print(f"{mpqp.name}: {len(partition)} regions in {partition.stats['seconds']:.4f} s")
mpc, oass, real_time = empc.OnlineSolver(mpqp), empc.OnlineSolver(mpqp), empc.OnlineSolver(mpqp, n_intervals=6)
x, traces = np.array([20.0, 15.0]), []  # queues (vehicles) at the first cycle
for cycle, demand in enumerate([1.3, 0.7, 1.2, 0.9], start=1):  # arrivals vary around 38 a cycle
    mpc.reset()  # MPC solves every cycle from scratch
    solutions = [solver.solve(x) for solver in (mpc, oass, real_time)]
    u = solutions[1].z[:2]  # green times of this cycle (s)
    assert all(np.allclose(s.z, solutions[0].z, atol=1e-6) for s in solutions)
    assert np.allclose(partition.evaluate(x), solutions[0].z, atol=1e-6)
    changes = " / ".join(str(s.changes) for s in solutions)
    print(f"cycle {cycle}: x = {np.round(x, 1)}, u = {np.round(u, 2)}, changes MPC / OASS / real-time (6 intervals) = {changes}")
    traces += solutions[1].traces
    x = np.maximum(x - 0.48 * u + 38.0 * demand, 0.0)  # store-and-forward: x(k+1) = x(k) + B u(k) + d
output = sys.argv[1] if len(sys.argv) > 1 else "traffic2d.svg"
with open(output, "w") as out:
    out.write(partition.plot(traces=traces, title="traffic2d, N = 3, soft: four cycles of OASS"))
print(f"wrote {output}")
