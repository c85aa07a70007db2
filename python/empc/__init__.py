"""Explicit MPC in Python over the empc Rust crates.

The problem is a multi-parametric QP (mpQP)::

    minimize over z   1/2 z'Hz + (f + F theta)'z
    subject to        G z <= w + S theta        (rows in `equalities` hold with =)
    parameters        theta_A theta <= theta_b

- ``Mpqp(H, f, F, G, w, S, theta_A, theta_b, equalities=None)``, ``Mpqp.from_file``,
  ``example("traffic2d", horizon=3, soft=False)``;
- ``mpqp.regions()`` -> ``Partition`` of critical regions (``Region``), with
  ``locate``, ``evaluate``, ``evaluate_many``, ``save``/``load``, ``plot`` (SVG);
- ``OnlineSolver(mpqp)`` -> ``solve(theta)`` -> ``Solution`` (the online active
  set strategy, warm-started, with a change budget and the real-time split);
- ``verify(mpqp, partition=None, traces=None, certify=False)`` -> ``Report``;
- ``html(partition, traces=None, ns=1)`` -> the teaching page as an HTML string;
- ``from_ppopt(program)``, ``to_ppopt(mpqp)`` and ``Partition.compare(solution)``
  for PPOPT users.

Arrays are float64 numpy arrays (anything numpy converts), copied once; a
wrong shape raises ValueError naming the argument and the expected shape, a
file that cannot be read raises OSError.
"""

from typing import Any, Optional

import numpy as np

from ._empc import (
    Mpqp,
    OnlineSolver,
    Partition,
    Region,
    Report,
    Solution,
    Trace,
    __version__,
    example,
    html,
    verify,
)

__all__ = [
    "Mpqp",
    "OnlineSolver",
    "Partition",
    "Region",
    "Report",
    "Solution",
    "Trace",
    "__version__",
    "example",
    "from_ppopt",
    "html",
    "to_ppopt",
    "verify",
]


def _column(x: Any) -> np.ndarray:
    return np.ravel(np.asarray(x, dtype=np.float64))


def from_ppopt(program: Any, name: Optional[str] = None) -> Mpqp:
    """The Mpqp of a PPOPT ``MPQP_Program``.

    PPOPT writes ``min 1/2 x'Qx + theta'H'x + c'x`` s.t. ``A x <= b + F theta``,
    ``A_t theta <= b_t``, so its names map as Q -> H, c -> f, H -> F, A -> G,
    b -> w, F -> S, A_t -> theta_A, b_t -> theta_b, equality_indices ->
    equalities. The program is converted as it stands (after any scaling or
    row removal PPOPT's constructor did), so that row indices agree with the
    active sets of PPOPT's solution. PPOPT's terms without z (c_c, c_t, Q_t)
    do not change the optimizer and are left out.
    """
    return Mpqp(
        H=np.asarray(program.Q, dtype=np.float64),
        f=_column(program.c),
        F=np.asarray(program.H, dtype=np.float64),
        G=np.asarray(program.A, dtype=np.float64),
        w=_column(program.b),
        S=np.asarray(program.F, dtype=np.float64),
        theta_A=np.asarray(program.A_t, dtype=np.float64),
        theta_b=_column(program.b_t),
        equalities=[int(i) for i in (getattr(program, "equality_indices", None) or [])],
        name=name,
    )


def to_ppopt(mpqp: Mpqp, post_process: bool = True) -> Any:
    """A PPOPT ``MPQP_Program`` of an Mpqp (needs ``ppopt``): the inverse
    name map of ``from_ppopt``, with column vectors for b, c and b_t.

    PPOPT's constructor may scale and drop rows (``post_process=True``, its
    default); ``from_ppopt`` of the result then differs from ``mpqp`` by
    those changes."""
    from ppopt.mpqp_program import MPQP_Program

    return MPQP_Program(
        A=mpqp.G,
        b=mpqp.w.reshape(-1, 1),
        c=mpqp.f.reshape(-1, 1),
        H=mpqp.F,
        Q=mpqp.H,
        A_t=mpqp.theta_A,
        b_t=mpqp.theta_b.reshape(-1, 1),
        F=mpqp.S,
        equality_indices=list(mpqp.equalities),
        post_process=post_process,
    )
