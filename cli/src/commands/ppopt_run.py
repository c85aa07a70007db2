# Runs PPOPT (the anchor of `empc bench regions --ppopt PYTHON`) on one
# mpqp-v1 file and prints {"regions", "seconds"} as JSON on its last line.
# The call is the one that made the shared files' `reference` (see the
# anchors' README): MPQP_Program(A=G, b=w, c=f, H=F, Q=H, A_t=theta_A,
# b_t=theta_b, F=S, equality_indices=equalities) with gurobi LPs and QPs.
# Only solve_mpqp is timed.
import json
import sys
import time

import numpy as np
from ppopt.mp_solvers.solve_mpqp import mpqp_algorithm, solve_mpqp
from ppopt.mpqp_program import MPQP_Program
from ppopt.solver import Solver

path, algorithm = sys.argv[1], sys.argv[2]
d = json.load(open(path))
n, p = len(d["H"]), len(d["theta_A"][0])


def col(v):
    return np.array(v, dtype=float).reshape(-1, 1)


def mat(m, cols):
    return np.array(m, dtype=float).reshape(-1, cols)


program = MPQP_Program(
    A=mat(d["G"], n), b=col(d["w"]), c=col(d["f"]), H=mat(d["F"], p), Q=mat(d["H"], n),
    A_t=mat(d["theta_A"], p), b_t=col(d["theta_b"]), F=mat(d["S"], p),
    equality_indices=d["equalities"], solver=Solver({"lp": "gurobi", "qp": "gurobi"}),
)
start = time.perf_counter()
solution = solve_mpqp(program, getattr(mpqp_algorithm, algorithm))
seconds = time.perf_counter() - start
print(json.dumps({"regions": len(solution.critical_regions), "seconds": seconds}))
