"""verify: the verdict on a correct partition and its OASS paths, on a
corrupted partition, and its error paths."""

import json

import pytest

import empc
from conftest import far_pair, problem_path


def test_a_correct_partition_and_its_paths_verify():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    partition = mpqp.regions()
    report = empc.verify(mpqp, partition=partition, samples=100, paths=4, seed=1, certify=True)
    assert report.ok, str(report)
    assert report.failures == []
    checks = report.checks
    assert checks and all(c["failed"] == 0 for c in checks.values())
    assert sum(c["checked"] for c in checks.values()) > 100
    assert report.to_dict()["ok"] is True
    assert "Report(ok=True" in repr(report)


def test_the_online_solver_traces_verify():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N2"))
    start, target = far_pair(mpqp.regions())
    solver = empc.OnlineSolver(mpqp, n_intervals=2)
    solver.solve(start)
    traces = solver.solve(target).traces + solver.solve(start).traces
    assert len(traces) == 4 and sum(len(t) for t in traces) >= 4
    report = empc.verify(mpqp, traces=traces)
    assert report.ok, str(report)
    # Only the given traces: no partition checks, no random paths.
    assert not any(name.startswith("partition.") for name in report.checks)


def test_a_corrupted_partition_fails_with_a_report(tmp_path):
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    path = tmp_path / "p.json"
    mpqp.regions().save(path)
    doc = json.loads(path.read_text())
    # Shift the explicit law of the largest region: z is then wrong there.
    biggest = max(doc["regions"], key=lambda r: r["chebyshev"]["radius"])
    biggest["primal"]["k"] = [v + 1.0 for v in biggest["primal"]["k"]]
    path.write_text(json.dumps(doc))
    corrupted = empc.Partition.load(path)
    report = empc.verify(mpqp, partition=corrupted, samples=100, paths=0, seed=1)
    assert not report.ok
    failed = [name for name, c in report.checks.items() if c["failed"] > 0]
    assert failed
    assert report.failures and {"check", "location", "message"} <= set(report.failures[0])
    assert report.to_dict()["ok"] is False


def test_verify_errors():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N3"))
    other = empc.Mpqp.from_file(problem_path("traffic2d-N2")).regions()
    with pytest.raises(ValueError, match="partition"):
        empc.verify(mpqp, partition=other)
    with pytest.raises(ValueError, match="traces"):
        empc.verify(mpqp, traces=[42])
    with pytest.raises(OSError):
        empc.verify(mpqp, traces=["/nonexistent/trace.json"])
    start, target = far_pair(other)
    solver = empc.OnlineSolver(other.problem)
    solver.solve(start)
    foreign = solver.solve(target).traces
    with pytest.raises(ValueError, match="traces"):
        empc.verify(mpqp, traces=foreign)
