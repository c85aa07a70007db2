"""Shared paths and problems for the tests of the empc Python package.

The shared data lives beside the repository (../shared from its root), as for
the Rust tests."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
PROBLEMS = SHARED / "problems"
SEQUENCES = SHARED / "sequences"


def problem_path(name: str) -> Path:
    path = PROBLEMS / f"{name}.json"
    if not path.exists():
        pytest.skip(f"{path} is missing (the shared data sits beside the repository)")
    return path


def sequence_path(name: str) -> Path:
    path = SEQUENCES / f"{name}.json"
    if not path.exists():
        pytest.skip(f"{path} is missing (the shared data sits beside the repository)")
    return path


def far_pair(partition):
    """The Chebyshev centers of the two regions farthest apart: a homotopy
    between them crosses the partition."""
    import numpy as np

    centers = [r.chebyshev_center for r in partition]
    pairs = [(np.linalg.norm(a - b), i, j) for i, a in enumerate(centers) for j, b in enumerate(centers) if i < j]
    _, i, j = max(pairs)
    return centers[i], centers[j]
