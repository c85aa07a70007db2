"""Type stubs of the compiled core of empc (see the package docstring)."""

import os
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Vector = npt.NDArray[np.float64]
Matrix = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]

__version__: str

class Mpqp:
    """A validated mpQP: minimize 1/2 z'Hz + (f + F theta)'z subject to
    G z <= w + S theta (rows in `equalities` with =), theta_A theta <= theta_b.

    H (n, n) symmetric positive definite, f (n,), F (n, p), G (m, n), w (m,),
    S (m, p), theta_A (q, p), theta_b (q,). ValueError names a bad argument.
    """

    def __init__(
        self,
        H: ArrayLike,
        f: ArrayLike,
        F: ArrayLike,
        G: ArrayLike,
        w: ArrayLike,
        S: ArrayLike,
        theta_A: ArrayLike,
        theta_b: ArrayLike,
        equalities: Optional[Sequence[int]] = None,
        name: Optional[str] = None,
    ) -> None: ...
    @staticmethod
    def from_file(path: PathLike) -> "Mpqp":
        """Reads an mpqp-v1 JSON file (OSError, ValueError)."""
    def to_file(self, path: PathLike) -> None:
        """Writes an mpqp-v1 JSON file."""
    def info(self) -> Dict[str, Any]:
        """Dimensions, cond(H) (``condition_number_h``: exact up to n = 200, a
        lower-bound estimate above; ``condition_number_h_exact`` says which),
        Chebyshev balls of the parameter set and of the feasible parameter set."""
    def regions(
        self,
        threads: int = 1,
        progress: Union[None, bool, Callable[[int, int, float], Any]] = None,
        algorithm: str = "graph",
        min_radius: Optional[float] = None,
    ) -> "Partition":
        """Enumerates the critical regions (GIL released, Ctrl-C stops it)."""
    def reference(self, theta: ArrayLike) -> Dict[str, Any]:
        """QP(theta) by Clarabel: status, and z, active_set, objective."""
    @property
    def name(self) -> str: ...
    @property
    def n(self) -> int: ...
    @property
    def m(self) -> int: ...
    @property
    def p(self) -> int: ...
    @property
    def q(self) -> int: ...
    @property
    def H(self) -> Matrix: ...
    @property
    def f(self) -> Vector: ...
    @property
    def F(self) -> Matrix: ...
    @property
    def G(self) -> Matrix: ...
    @property
    def w(self) -> Vector: ...
    @property
    def S(self) -> Matrix: ...
    @property
    def theta_A(self) -> Matrix: ...
    @property
    def theta_b(self) -> Vector: ...
    @property
    def equalities(self) -> List[int]: ...
    @property
    def thetas(self) -> Optional[Matrix]:
        """Sequence files: the parameters, shape (k, p)."""
    @property
    def z_ref(self) -> Optional[List[Optional[Vector]]]:
        """Sequence files: the reference optimum per parameter."""
    @property
    def truth(self) -> Optional[Any]:
        """The file's `truth` key, if any."""

class Region:
    """A critical region: A theta <= b, z = K theta + k, lambda = L theta + l."""

    @property
    def id(self) -> int: ...
    @property
    def active_set(self) -> List[int]: ...
    @property
    def A(self) -> Matrix: ...
    @property
    def b(self) -> Vector: ...
    @property
    def K(self) -> Matrix: ...
    @property
    def k(self) -> Vector: ...
    @property
    def L(self) -> Matrix: ...
    @property
    def l(self) -> Vector: ...
    @property
    def chebyshev_center(self) -> Vector: ...
    @property
    def chebyshev_radius(self) -> float: ...
    @property
    def neighbors(self) -> List[Optional[int]]: ...
    @property
    def origins(self) -> List[Tuple[str, int]]: ...
    def contains(self, theta: ArrayLike) -> bool: ...
    def law(self, theta: ArrayLike) -> Vector: ...

class Partition:
    """The critical regions of an mpQP and its explicit law."""

    def __len__(self) -> int: ...
    def __getitem__(self, index: int) -> Region: ...
    def __iter__(self) -> Iterator[Region]: ...
    @property
    def problem(self) -> Mpqp: ...
    @property
    def stats(self) -> Dict[str, Any]: ...
    def adjacency(self) -> List[Tuple[int, int]]: ...
    def locate(self, theta: ArrayLike) -> Optional[int]:
        """The id of the region holding theta (p,), None outside."""
    def evaluate(self, theta: ArrayLike) -> Optional[Vector]:
        """z (n,) at theta (p,) by the explicit law, None outside."""
    def evaluate_many(self, thetas: ArrayLike) -> Matrix:
        """z (k, n) at thetas (k, p); NaN rows outside."""
    def save(self, path: PathLike) -> None: ...
    @staticmethod
    def load(path: PathLike) -> "Partition": ...
    def plot(
        self,
        label: str = "id",
        color: str = "region",
        traces: Optional[Sequence["Trace"]] = None,
        slice: Optional[Tuple[int, int]] = None,
        at: Optional[ArrayLike] = None,
        width: int = 1200,
        height: int = 900,
        title: Optional[str] = None,
        legend: bool = True,
    ) -> str:
        """The partition picture as an SVG string."""
    def _repr_svg_(self) -> Optional[str]: ...
    def compare(self, ppopt_solution: Any) -> Dict[str, Any]:
        """Regions found by one of empc and PPOPT and not the other."""

class Trace:
    """One homotopy in the empc-trace-v1 format."""

    @staticmethod
    def load(path: PathLike) -> "Trace": ...
    def save(self, path: PathLike) -> None: ...
    @property
    def theta_from(self) -> Vector: ...
    @property
    def theta_to(self) -> Vector: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def __len__(self) -> int: ...

class Solution:
    """The outcome of OnlineSolver.solve: status "optimal", "infeasible" or
    "budget_spent"."""

    @property
    def status(self) -> str: ...
    @property
    def z(self) -> Optional[Vector]: ...
    @property
    def lambda_(self) -> Optional[Vector]: ...
    @property
    def active_set(self) -> List[int]: ...
    @property
    def theta_reached(self) -> Vector: ...
    @property
    def changes(self) -> int: ...
    @property
    def cold(self) -> bool: ...
    @property
    def steps(self) -> List[Dict[str, Any]]: ...
    @property
    def traces(self) -> List[Trace]: ...
    @property
    def counters(self) -> Dict[str, int]: ...

class OnlineSolver:
    """The online active set strategy, warm-started from the previous call."""

    max_changes: Optional[int]
    n_intervals: int
    def __init__(
        self, mpqp: Mpqp, max_changes: Optional[int] = None, n_intervals: int = 1
    ) -> None: ...
    def solve(self, theta: ArrayLike) -> Solution: ...
    def reset(self) -> None: ...

class Report:
    """The verifier's verdict."""

    @property
    def ok(self) -> bool: ...
    @property
    def checks(self) -> Dict[str, Dict[str, int]]: ...
    @property
    def failures(self) -> List[Dict[str, str]]: ...
    def to_dict(self) -> Dict[str, Any]: ...

def example(
    name: str, horizon: int = 3, soft: bool = False, variant: str = "base"
) -> Mpqp:
    """A built-in example ("traffic2d": the paper's 2D traffic example)."""

def verify(
    mpqp: Mpqp,
    partition: Optional[Partition] = None,
    traces: Optional[Sequence[Union[Trace, PathLike]]] = None,
    certify: bool = False,
    samples: int = 200,
    paths: Optional[int] = None,
    seed: int = 0,
    threads: int = 1,
    allow_interrupted: bool = False,
) -> Report:
    """Checks a partition and OASS paths against KKT and Clarabel: the checks
    of ``empc verify`` (same code). ``allow_interrupted`` accepts traces that
    end because a change budget ran out. Ctrl-C stops it."""

def html(
    partition: Partition,
    traces: Optional[Sequence[Union[Trace, PathLike]]] = None,
    ns: int = 1,
    slice: Optional[Tuple[int, int]] = None,
    at: Optional[ArrayLike] = None,
    title: Optional[str] = None,
) -> str:
    """The teaching page of a partition as a self-contained HTML string:
    the partition, point queries, straight homotopy paths with their facet
    crossings, each trace with the verifier's verdict (a failed trace shows
    its verdict; no exception), and the real-time variant's ``ns`` sample
    intervals. For p > 2, ``slice=(i, j)`` and ``at`` choose the plane."""
