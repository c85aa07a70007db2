"""Mpqp: construction from arrays and files, info, examples, and every error path."""

import numpy as np
import pytest

import empc
from conftest import problem_path


def small():
    """min 1/2|z|^2 + theta z  s.t. -1 <= z <= 1, theta in [-2, 2] (n = p = 1)."""
    return dict(
        H=[[1.0]],
        f=[0.0],
        F=[[1.0]],
        G=[[1.0], [-1.0]],
        w=[1.0, 1.0],
        S=[[0.0], [0.0]],
        theta_A=[[1.0], [-1.0]],
        theta_b=[2.0, 2.0],
    )


def test_arrays_in_any_order_and_dtype_give_the_same_problem():
    a = empc.Mpqp(**small())
    d = small()
    d["G"] = np.asfortranarray(np.array(d["G"], dtype=np.float32))
    d["H"] = np.array([[1]], dtype=np.int64)
    b = empc.Mpqp(**d)
    for name in ["H", "f", "F", "G", "w", "S", "theta_A", "theta_b"]:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.n, a.m, a.p, a.q) == (1, 2, 1, 2)


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("H", [1.0], "H: expected a 2-D array of shape (n, n), got shape (1,)"),
        ("H", [[1.0, 0.0]], "H: expected a square 2-D array of shape (n, n), got shape (1, 2)"),
        ("f", [0.0, 1.0], "f: expected a 1-D array of shape (1,), got shape (2,)"),
        ("F", [[1.0], [2.0]], "F: expected a 2-D array of shape (1, p), got shape (2, 1)"),
        ("G", [[1.0, 0.0]], "G: expected a 2-D array of shape (m, 1), got shape (1, 2)"),
        ("w", [1.0], "w: expected a 1-D array of shape (2,), got shape (1,)"),
        ("S", [[0.0]], "S: expected a 2-D array of shape (2, 1), got shape (1, 1)"),
        ("theta_A", [1.0, -1.0], "theta_A: expected a 2-D array of shape (q, 1), got shape (2,)"),
        ("theta_b", [[2.0, 2.0]], "theta_b: expected a 1-D array of shape (2,), got shape (1, 2)"),
        ("H", [["a"]], "H: expected an array of float64"),
    ],
)
def test_bad_shapes_raise_value_error_naming_the_argument(field, value, message):
    d = small()
    d[field] = value
    with pytest.raises(ValueError) as err:
        empc.Mpqp(**d)
    assert str(err.value).startswith(message)


def test_bad_values_raise_value_error_naming_the_field():
    d = small()
    d["H"] = [[-1.0]]
    with pytest.raises(ValueError, match="`H`: not positive definite"):
        empc.Mpqp(**d)
    d = small()
    d["w"] = [1.0, float("nan")]
    with pytest.raises(ValueError, match="`w`"):
        empc.Mpqp(**d)
    d = small()
    d["theta_b"] = [-3.0, -3.0]
    with pytest.raises(ValueError, match="parameter set is empty"):
        empc.Mpqp(**d)
    with pytest.raises(ValueError, match="`equalities`"):
        empc.Mpqp(**small(), equalities=[5])


def test_file_round_trip_and_info(tmp_path):
    mpqp = empc.Mpqp.from_file(problem_path("traffic2d-N2"))
    assert mpqp.name == "traffic2d-N2"
    out = tmp_path / "copy.json"
    mpqp.to_file(out)
    again = empc.Mpqp.from_file(str(out))
    for name in ["H", "f", "F", "G", "w", "S", "theta_A", "theta_b"]:
        np.testing.assert_array_equal(getattr(mpqp, name), getattr(again, name))
    info = mpqp.info()
    assert (info["n"], info["m"], info["p"]) == (4, 18, 2)
    assert not info["parameter_set"]["empty"] and info["parameter_set"]["bounded"]
    assert info["feasible_parameter_set"]["chebyshev_radius"] > 0
    assert info["condition_number_h"] >= 1.0
    assert info["condition_number_h_exact"]


def test_file_errors_are_os_and_value_errors(tmp_path):
    with pytest.raises(OSError):
        empc.Mpqp.from_file(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "mpqp-v1", "H": [[1]]}')
    with pytest.raises(ValueError):
        empc.Mpqp.from_file(bad)
    with pytest.raises(OSError):
        empc.Mpqp(**small()).to_file(tmp_path / "no" / "such" / "dir.json")


def test_example_matches_the_shared_traffic2d_file():
    built = empc.example("traffic2d", horizon=2)
    shared = empc.Mpqp.from_file(problem_path("traffic2d-N2"))
    for name in ["H", "F", "G", "w", "S", "theta_A", "theta_b"]:
        np.testing.assert_allclose(getattr(built, name), getattr(shared, name), rtol=1e-12, atol=1e-12)
    soft = empc.example("traffic2d", horizon=3, soft=True)
    assert soft.n > 6
    with pytest.raises(ValueError, match="name"):
        empc.example("nosuch")
    with pytest.raises(ValueError, match="horizon"):
        empc.example("traffic2d", horizon=0)
    with pytest.raises(ValueError, match="variant"):
        empc.example("traffic2d", variant="nosuch")


def test_reference_solve_by_clarabel():
    mpqp = empc.Mpqp(**small())
    ref = mpqp.reference([0.5])
    assert ref["status"] == "solved"
    np.testing.assert_allclose(ref["z"], [-0.5], atol=1e-7)
    ref = mpqp.reference(np.array([1.5]))
    np.testing.assert_allclose(ref["z"], [-1.0], atol=1e-7)
    assert ref["active_set"] == [1]
    with pytest.raises(ValueError, match=r"theta: expected a 1-D array of shape \(1,\)"):
        mpqp.reference([1.0, 2.0])


def test_docstrings_and_help_read_well():
    for name in empc.__all__:
        obj = getattr(empc, name)
        if name != "__version__":
            assert obj.__doc__, name
    assert "minimize" in empc.Mpqp.__doc__
    assert "locate" in empc.Partition.__doc__
