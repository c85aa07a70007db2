"""The PPOPT round trip (runs where ppopt installs): an Mpqp goes to PPOPT and
back, PPOPT enumerates it, and empc's partition of the same program matches
PPOPT's regions."""

import numpy as np
import pytest

import empc
from conftest import problem_path

ppopt = pytest.importorskip("ppopt")
from ppopt.mp_solvers.solve_mpqp import mpqp_algorithm, solve_mpqp  # noqa: E402

@pytest.mark.parametrize("name", ["traffic2d-N2", "ppopt-factory"])
def test_round_trip_and_comparison(name):
    original = empc.Mpqp.from_file(problem_path(name))
    # Without PPOPT's post-processing the cost and the parameter set come back
    # as they were; PPOPT always scales the constraint rows [G -S | w] to
    # unit norm of G's row, which changes no constraint.
    raw = empc.from_ppopt(empc.to_ppopt(original, post_process=False))
    for field in ["H", "f", "F", "theta_A", "theta_b"]:
        np.testing.assert_array_equal(getattr(raw, field), getattr(original, field))
    assert raw.equalities == original.equalities
    scale = np.linalg.norm(raw.G, axis=1) / np.linalg.norm(original.G, axis=1)
    assert np.all(scale > 0)
    for field in ["G", "S"]:
        np.testing.assert_allclose(getattr(raw, field), scale[:, None] * getattr(original, field), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(raw.w, scale * original.w, rtol=1e-12, atol=1e-14)
    # PPOPT's processed program, enumerated by both tools.
    program = empc.to_ppopt(original)
    mpqp = empc.from_ppopt(program, name=name)
    partition = mpqp.regions()
    solution = solve_mpqp(program, mpqp_algorithm.graph)
    c = partition.compare(solution)
    assert c["empc_regions"] == len(partition) == original.truth["regions"]
    assert c["ppopt_regions"] == len(solution.critical_regions)
    assert c["ppopt_distinct"] == original.truth["regions"]
    assert c["only_empc"] == [] and c["only_ppopt"] == []


def test_compare_lists_the_regions_one_side_misses():
    original = empc.Mpqp.from_file(problem_path("traffic2d-N2"))
    program = empc.to_ppopt(original)
    partition = empc.from_ppopt(program).regions()
    solution = solve_mpqp(program, mpqp_algorithm.graph)
    # Drop PPOPT's regions that hold the center of empc's largest region.
    biggest = max(partition, key=lambda r: r.chebyshev_radius)
    c0 = biggest.chebyshev_center
    kept = [r for r in solution.critical_regions if not np.all(r.E @ c0 <= np.ravel(r.f) + 1e-9)]
    assert len(kept) < len(solution.critical_regions)
    solution.critical_regions = kept
    c = partition.compare(solution)
    assert [e["index"] for e in c["only_empc"]] == [biggest.id]
    assert c["only_empc"][0]["chebyshev_radius"] == biggest.chebyshev_radius
    assert c["only_ppopt"] == []
