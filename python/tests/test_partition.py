"""Partition: region counts of the shared problems, the explicit law against
the Rust point location and against Clarabel, evaluate_many, files, pictures."""

import _thread
import signal
import threading
import time

import numpy as np
import pytest

import empc
from conftest import far_pair, problem_path

# Shared problems whose enumeration takes well under a second in debug builds,
# with the consensus region count of their `truth` key.
COUNTED = [
    "traffic2d-N1",
    "traffic2d-N2",
    "traffic2d-N3",
    "traffic2d-N4",
    "traffic2d-P0-N3",
    "traffic2d-eqcycle-N3",
    "traffic2d-x0toN-N3",
    "ppopt-factory",
    "ppopt-portfolio8",
    "ppopt-gen-x4-t2-m10-s1",
    "dblint-N5",
    "dblint-N10",
    "rand4x2-s4-N2",
]


@pytest.mark.parametrize("name", COUNTED)
def test_region_counts_of_the_shared_problems(name):
    mpqp = empc.Mpqp.from_file(problem_path(name))
    partition = mpqp.regions()
    assert len(partition) == mpqp.truth["regions"]
    assert partition.stats["regions"] == len(partition)
    assert partition.stats["unresolved_facets"] == 0


def sample_box(mpqp, count, seed):
    """Seeded uniform points of a box around the feasible parameter set's
    Chebyshev ball, wider than the ball so that some fall outside."""
    info = mpqp.info()["feasible_parameter_set"]
    center = np.array(info["chebyshev_center"])
    span = 1.5 * info["chebyshev_radius"]
    rng = np.random.default_rng(seed)
    return center + rng.uniform(-span, span, size=(count, mpqp.p))


@pytest.mark.parametrize("name", ["traffic2d-N3", "ppopt-gen-x4-t2-m10-s1", "rand4x2-s4-N2"])
def test_evaluate_agrees_with_the_region_law_and_clarabel(name):
    mpqp = empc.Mpqp.from_file(problem_path(name))
    partition = mpqp.regions()
    thetas = sample_box(mpqp, 60, seed=7)
    inside = 0
    for theta in thetas:
        z = partition.evaluate(theta)
        rid = partition.locate(theta)
        ref = mpqp.reference(theta)
        if rid is None:
            assert z is None
            # Outside the partition the QP is infeasible or theta is outside
            # the parameter set.
            in_set = np.all(mpqp.theta_A @ theta <= mpqp.theta_b + 1e-9)
            assert ref["status"] != "solved" or not in_set
            continue
        inside += 1
        region = partition[rid]
        assert region.contains(theta)
        np.testing.assert_allclose(z, region.K @ theta + region.k, atol=1e-9)
        np.testing.assert_allclose(z, region.law(theta), atol=1e-12)
        assert ref["status"] == "solved"
        scale = 1.0 + np.abs(ref["z"]).max()
        assert np.abs(z - ref["z"]).max() <= 1e-5 * scale
    assert inside > 10


def test_evaluate_many_matches_evaluate_with_nan_rows_outside():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    partition = mpqp.regions()
    thetas = sample_box(mpqp, 200, seed=3)
    many = partition.evaluate_many(thetas)
    assert many.shape == (200, mpqp.n) and many.dtype == np.float64
    outside = 0
    for theta, row in zip(thetas, many):
        z = partition.evaluate(theta)
        if z is None:
            outside += 1
            assert np.isnan(row).all()
        else:
            np.testing.assert_array_equal(row, z)
    assert 0 < outside < 200
    # F-ordered and list input give the same rows; an empty batch is fine.
    np.testing.assert_array_equal(partition.evaluate_many(np.asfortranarray(thetas)), many)
    np.testing.assert_array_equal(partition.evaluate_many(thetas[:3].tolist()), many[:3])
    assert partition.evaluate_many(np.zeros((0, 2))).shape == (0, mpqp.n)


def test_region_attributes():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N2"))
    partition = mpqp.regions()
    ids = []
    for region in partition:
        ids.append(region.id)
        r = region.A.shape[0]
        assert region.A.shape == (r, 2) and region.b.shape == (r,)
        assert region.K.shape == (mpqp.n, 2) and region.k.shape == (mpqp.n,)
        a = len(region.active_set)
        assert region.L.shape == (a, 2) and region.l.shape == (a,)
        assert len(region.neighbors) == r and len(region.origins) == r
        c = region.chebyshev_center
        assert np.all(region.A @ c <= region.b - region.chebyshev_radius * 0.999)
        assert partition.locate(c) == region.id
        for n in region.neighbors:
            assert n is None or 0 <= n < len(partition)
    assert ids == list(range(len(partition)))
    assert partition[-1].id == len(partition) - 1
    with pytest.raises(IndexError):
        partition[len(partition)]
    for i, j in partition.adjacency():
        assert i < j


def test_save_load_round_trip_and_file_errors(tmp_path):
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    partition = mpqp.regions()
    path = tmp_path / "p.json"
    partition.save(path)
    again = empc.Partition.load(str(path))
    assert len(again) == len(partition)
    thetas = sample_box(mpqp, 50, seed=11)
    np.testing.assert_array_equal(again.evaluate_many(thetas), partition.evaluate_many(thetas))
    with pytest.raises(OSError):
        empc.Partition.load(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "empc-partition-v1"}')
    with pytest.raises(ValueError):
        empc.Partition.load(bad)
    with pytest.raises(OSError):
        partition.save(tmp_path / "no" / "dir" / "p.json")


def test_point_errors_name_the_argument():
    partition = empc.Mpqp.from_file(problem_path("traffic2d-N1")).regions()
    with pytest.raises(ValueError, match=r"theta: expected a 1-D array of shape \(2,\), got shape \(3,\)"):
        partition.evaluate([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"theta: expected a 1-D array of shape \(2,\)"):
        partition.locate(np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"thetas: expected a 2-D array of shape \(k, 2\), got shape \(4,\)"):
        partition.evaluate_many(np.zeros(4))
    with pytest.raises(ValueError, match="algorithm"):
        empc.Mpqp.from_file(problem_path("traffic2d-N1")).regions(algorithm="nosuch")


def test_combinatorial_and_threads_find_the_same_regions():
    mpqp = empc.Mpqp.from_file(problem_path("ppopt-gen-x4-t2-m10-s1"))
    graph = mpqp.regions()
    comb = mpqp.regions(algorithm="combinatorial")
    two = mpqp.regions(threads=2)
    assert len(graph) == len(comb) == len(two)
    key = lambda p: sorted(tuple(r.active_set) for r in p)
    assert key(graph) == key(two)


def test_plot_is_an_svg_with_one_fill_per_region():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    partition = mpqp.regions()
    svg = partition.plot(title="traffic2d N = 3")
    assert svg.lstrip().startswith("<svg") or svg.lstrip().startswith("<?xml")
    assert svg.count('class="region"') == len(partition)
    assert partition._repr_svg_().count('class="region"') == len(partition)
    start, target = far_pair(partition)
    solver = empc.OnlineSolver(mpqp)
    solver.solve(start)
    sol = solver.solve(target)
    assert len(sol.steps) >= 2
    with_path = partition.plot(traces=sol.traces, label="active_set", color="cost")
    assert with_path.count('class="region"') == len(partition)
    assert with_path.count('class="breakpoint"') >= 1
    with pytest.raises(ValueError, match="label"):
        partition.plot(label="nosuch")
    with pytest.raises(ValueError, match="width"):
        partition.plot(width=10)


def test_plot_of_a_three_parameter_problem_needs_a_slice():
    mpqp = empc.Mpqp.from_file(problem_path("ppopt-gen-x6-t3-m15-s2"))
    partition = mpqp.regions()
    with pytest.raises(ValueError, match="slice"):
        partition.plot()
    assert partition._repr_svg_() is None
    center = mpqp.info()["feasible_parameter_set"]["chebyshev_center"]
    svg = partition.plot(slice=(0, 1), at=center)
    assert 'class="region"' in svg


def test_progress_callback_and_its_errors():
    mpqp = empc.Mpqp.from_file(problem_path("ppopt-gen-x4-t2-m10-s1"))
    calls = []
    partition = mpqp.regions(progress=lambda r, f, s: calls.append((r, f, s)))
    assert calls and calls[-1][0] <= len(partition)

    def boom(r, f, s):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        mpqp.regions(progress=boom)


def test_ctrl_c_interrupts_the_enumeration():
    mpqp = empc.Mpqp.from_file(problem_path("ppopt-gen-x6-t3-m15-s2"))
    seen = threading.Event()

    def on_sigint(signum, frame):
        seen.set()
        raise KeyboardInterrupt

    def press_ctrl_c(regions, frontier, seconds):
        # As if the user pressed Ctrl-C during the enumeration. The callback
        # waits until the waiting (main) thread has run the handler, so the
        # test does not depend on how fast a loaded machine schedules it.
        _thread.interrupt_main()
        seen.wait(30)

    old = signal.signal(signal.SIGINT, on_sigint)
    try:
        with pytest.raises(KeyboardInterrupt):
            mpqp.regions(progress=press_ctrl_c)
    finally:
        signal.signal(signal.SIGINT, old)
    assert seen.is_set()
    # The package works on after an interruption.
    assert len(mpqp.regions()) == mpqp.truth["regions"]
