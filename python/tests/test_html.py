"""html: the teaching page as a string, with the embedded data block the
page draws from, the verifier's verdict per trace, and its error paths."""

import json
import re

import pytest

import empc
from conftest import far_pair, problem_path


def embedded(page):
    """The page's data block (every `<` in it is written as \\u003c)."""
    match = re.search(r'<script type="application/json" id="empc-data">(.*?)</script>', page, re.S)
    assert match, "the page embeds its data"
    return json.loads(match.group(1))


def traffic_n2():
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N2"))
    partition = mpqp.regions()
    start, target = far_pair(partition)
    solver = empc.OnlineSolver(mpqp)
    solver.solve(start)
    return partition, solver.solve(target).traces


def test_the_page_embeds_the_partition_and_the_verdicts(tmp_path):
    partition, traces = traffic_n2()
    path = tmp_path / "t.json"
    traces[0].save(path)
    page = empc.html(partition, traces=[traces[0], str(path)], ns=3, title="N2 <page>")
    assert page.startswith("<!DOCTYPE html>")
    assert "default-src 'none'" in page
    # The title is escaped in the markup.
    assert "<title>N2 &lt;page&gt;</title>" in page
    data = embedded(page)
    assert data["format"] == "empc-html-data-v1"
    assert data["ns"] == 3
    assert len(data["partition"]["regions"]) == len(partition)
    assert len(data["colors"]) == len(partition)
    names = [t["name"] for t in data["traces"]]
    assert names == ["trace 1", str(path)]
    for t in data["traces"]:
        assert t["verdict"]["ok"], t["verdict"]["summary"]
        assert t["split"]["ns"] == 3 and len(t["split"]["changes"]) == 3
        assert len(t["events"]) == sum(1 for s in t["trace"]["steps"] if s["event"]["kind"] in ("added", "removed"))


def test_a_page_without_traces_has_the_default_title():
    partition, _ = traffic_n2()
    data = embedded(empc.html(partition))
    assert data["traces"] == [] and data["ns"] == 1
    assert data["title"] == "OASS across the critical regions of " + partition.problem.name
    assert data["view"] == {"axes": [0, 1], "at": None}


def test_a_wrong_trace_shows_its_failed_verdict(tmp_path):
    partition, traces = traffic_n2()
    path = tmp_path / "bad.json"
    traces[0].save(path)
    doc = json.loads(path.read_text())
    doc["steps"][0]["z"] = [v + 1.0 for v in doc["steps"][0]["z"]]
    path.write_text(json.dumps(doc))
    data = embedded(empc.html(partition, traces=[path]))
    verdict = data["traces"][0]["verdict"]
    assert verdict["ok"] is False and verdict["failed"] > 0
    assert verdict["summary"].startswith("FAILED")


def test_html_errors(tmp_path):
    partition, traces = traffic_n2()
    with pytest.raises(ValueError, match="ns"):
        empc.html(partition, ns=0)
    with pytest.raises(ValueError, match="slice, at"):
        empc.html(partition, slice=(0, 1))
    with pytest.raises(ValueError, match="slice axes"):
        empc.html(partition, slice=(0, 0), at=[1.0, 2.0])
    with pytest.raises(ValueError, match="at"):
        empc.html(partition, slice=(0, 1), at=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="traces"):
        empc.html(partition, traces=[42])
    with pytest.raises(OSError):
        empc.html(partition, traces=[tmp_path / "missing.json"])
    other = empc.Mpqp.from_file(problem_path("traffic2d-N3")).regions()
    with pytest.raises(ValueError, match="does not fit"):
        empc.html(other, traces=traces)
