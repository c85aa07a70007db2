"""OnlineSolver against the shared sequences' reference optima (quadprog),
the change budget and the real-time split."""

import json

import numpy as np
import pytest

import empc
from conftest import far_pair, problem_path, sequence_path


def assert_close(z, ref):
    scale = 1.0 + np.abs(ref).max()
    assert np.abs(z - ref).max() <= 1e-6 * scale


@pytest.mark.parametrize(
    "name, count, n_intervals",
    [
        ("traffic2d-N3-strict-walk", 500, 1),
        ("traffic2d-N3-strict-walk", 200, 4),
        ("traffic2d-N3-inputonly-random", 100, 1),
        ("traffic2d-N3-strict-random", 100, 1),
        ("traffic2d-N20-inputonly-random", 100, 3),
        ("randmpqp-n40-m120-p6", 300, 1),
    ],
)
def test_online_solver_follows_the_sequences(name, count, n_intervals):
    mpqp = empc.Mpqp.from_file(sequence_path(name))
    solver = empc.OnlineSolver(mpqp, n_intervals=n_intervals)
    thetas = mpqp.thetas[:count]
    z_ref = mpqp.z_ref[:count]
    warm = 0
    for k, (theta, ref) in enumerate(zip(thetas, z_ref)):
        sol = solver.solve(theta)
        if ref is None:
            assert sol.status == "infeasible" and sol.z is None
            continue
        assert sol.status == "optimal", (k, sol)
        assert_close(sol.z, ref)
        np.testing.assert_array_equal(sol.theta_reached, theta)
        if not sol.cold:
            warm += 1
            assert len(sol.traces) == n_intervals
            c = sol.counters
            assert sol.changes == c["added"] + c["removed"]
    if any(r is not None for r in z_ref):
        assert warm > 0


def test_change_budget_stops_on_the_way_and_the_next_call_goes_on():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    partition = mpqp.regions()
    start, target = far_pair(partition)
    free = empc.OnlineSolver(mpqp)
    free.solve(start)
    needed = free.solve(target).changes
    assert needed >= 2
    solver = empc.OnlineSolver(mpqp, max_changes=1)
    assert solver.solve(start).cold
    sol = solver.solve(target)
    assert sol.status == "budget_spent" and sol.changes == 1
    # The point reached is optimal for its own theta (the explicit law agrees).
    assert_close(sol.z, partition.evaluate(sol.theta_reached))
    calls = 1
    while sol.status == "budget_spent":
        sol = solver.solve(target)
        calls += 1
        assert calls <= needed + 1
    assert sol.status == "optimal"
    assert_close(sol.z, partition.evaluate(target))
    solver.max_changes = None
    assert solver.max_changes is None


def test_reset_and_split_settings():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    start, target = far_pair(mpqp.regions())
    solver = empc.OnlineSolver(mpqp, n_intervals=3)
    assert solver.solve(start).cold
    sol = solver.solve(target)
    assert sol.status == "optimal"
    assert not sol.cold and len(sol.traces) == 3
    assert sol.lambda_.shape == (len(sol.active_set),)
    assert set(sol.counters) >= {"steps", "added", "removed"}
    # The sub-homotopies join up: each starts where the previous one ended.
    for a, b in zip(sol.traces, sol.traces[1:]):
        np.testing.assert_allclose(a.theta_to, b.theta_from)
    solver.reset()
    assert solver.solve(target).cold
    with pytest.raises(ValueError, match="n_intervals"):
        empc.OnlineSolver(mpqp, n_intervals=0)
    with pytest.raises(ValueError, match="n_intervals"):
        solver.n_intervals = 0
    with pytest.raises(ValueError, match=r"theta: expected a 1-D array of shape \(2,\)"):
        solver.solve([1.0])
    with pytest.raises(ValueError, match="theta"):
        solver.solve([float("nan"), 1.0])


def test_traces_save_and_load(tmp_path):
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    start, target = far_pair(mpqp.regions())
    solver = empc.OnlineSolver(mpqp)
    solver.solve(start)
    sol = solver.solve(target)
    (trace,) = sol.traces
    assert len(trace) >= 2
    path = tmp_path / "t.json"
    trace.save(path)
    again = empc.Trace.load(path)
    assert len(again) == len(trace) == len(sol.steps)
    assert again.to_dict()["format"] == "empc-trace-v1"
    with pytest.raises(OSError):
        empc.Trace.load(tmp_path / "missing.json")


def test_unknown_keys_of_a_trace_file_warn(tmp_path):
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N2"))
    start, target = far_pair(mpqp.regions())
    solver = empc.OnlineSolver(mpqp)
    solver.solve(start)
    path = tmp_path / "t.json"
    solver.solve(target).traces[0].save(path)
    doc = json.loads(path.read_text())
    doc["colour"] = "blue"
    path.write_text(json.dumps(doc))
    with pytest.warns(UserWarning, match="unknown top-level key `colour` ignored"):
        again = empc.Trace.load(path)
    assert len(again) == len(doc["steps"])
    with pytest.warns(UserWarning, match="colour"):
        assert empc.verify(mpqp, traces=[path]).ok
