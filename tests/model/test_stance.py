"""The stance model and its file format: validation, errors, round trips."""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stances import stances

from forcedist import Stance
from forcedist.errors import InputError, StanceError, StanceFormatError
from forcedist.model.limits import MIN_NORMAL_LENGTH
from forcedist.model.stance import COINCIDENT_TOL, Contact, read_json_text

EXAMPLE = Path(__file__).parents[2] / "forcedist" / "data" / "asv-uneven.json"


def _two(**overrides: object) -> dict:
    data: dict = {
        "contacts": [
            {"name": "a", "position": [1, 0, 0], "normal": [0, 0, 1]},
            {"name": "b", "position": [-1, 0, 0], "normal": [0, 0, 2]},
        ],
        "mu": 0.5,
        "wrench": [0, 0, 10, 0, 0, 0],
    }
    data.update(overrides)
    return data


def test_example_file_loads_and_round_trips() -> None:
    stance = Stance.from_json(EXAMPLE)
    assert stance.n == 5 and stance.body is not None
    assert json.loads(stance.to_json()) == json.loads(EXAMPLE.read_text())
    np.testing.assert_allclose(stance.force[2], 3175 * (9.80665 + 0.03))


def test_normals_need_not_be_unit_and_mu_falls_back_to_the_stance() -> None:
    stance = Stance.from_dict(_two())
    np.testing.assert_allclose(stance.normals[1], [0, 0, 1])
    np.testing.assert_allclose(stance.mus, [0.5, 0.5])
    assert stance.contacts[1].normal.tolist() == [0, 0, 2]


def test_from_arrays_matches_from_dict() -> None:
    a = Stance.from_arrays([[1, 0, 0], [-1, 0, 0]], [[0, 0, 1], [0, 0, 2]], 0.5,
                           [0, 0, 10, 0, 0, 0], names=["a", "b"])
    assert a == Stance.from_dict(_two())


@pytest.mark.parametrize(
    ("text", "error", "match", "contact"),
    [
        ("{not json", StanceFormatError, "malformed JSON", None),
        (json.dumps(_two(extra=1)), StanceFormatError, "unknown key.*extra", None),
        (json.dumps(_two(mu=None) | {"mu": None}), StanceError, "no mu", 0),
        (json.dumps(_two(wrench=[0, 0, "nan", 0, 0, 0])), StanceFormatError, "wrench", None),
        (json.dumps(_two(wrench=[0, 0, 10, 0, 0]))[:-1] + "}", StanceFormatError, "shape", None),
        (json.dumps(_two(mu=0)), StanceError, "mu must be positive", None),
        (json.dumps(_two(mu=-0.3)), StanceError, "mu must be positive", None),
    ],
)
def test_bad_files(text: str, error: type, match: str, contact: int | None) -> None:
    with pytest.raises(error, match=match) as info:
        Stance.from_json(text)
    assert isinstance(info.value, ValueError)
    if contact is not None:
        assert info.value.contact == contact


def test_missing_mu_everywhere_names_the_contact() -> None:
    data = _two()
    del data["mu"]
    with pytest.raises(StanceError, match="contact 0: no mu") as info:
        Stance.from_dict(data)
    assert info.value.contact == 0


def test_non_finite_values_are_rejected() -> None:
    data = _two()
    data["contacts"][1]["position"] = [math.inf, 0, 0]
    with pytest.raises(StanceError, match="contact 1: position has non-finite") as info:
        Stance.from_dict(data)
    assert info.value.contact == 1
    data = _two(wrench=[0, 0, math.nan, 0, 0, 0])
    with pytest.raises(StanceError, match="wrench has non-finite"):
        Stance.from_dict(data)


def test_zero_normal_unknown_contact_key_and_bad_contact_mu() -> None:
    data = _two()
    data["contacts"][0]["normal"] = [0, 0, 0]
    with pytest.raises(StanceError, match="contact 0: normal is zero"):
        Stance.from_dict(data)
    data = _two()
    data["contacts"][1]["friction"] = 0.3
    with pytest.raises(StanceFormatError, match="contact 1: unknown key.*friction"):
        Stance.from_dict(data)
    data = _two()
    data["contacts"][1]["mu"] = -1
    with pytest.raises(StanceError, match="contact 1: mu must be positive"):
        Stance.from_dict(data)


def test_fewer_than_two_and_coincident_contacts() -> None:
    data = _two()
    data["contacts"] = data["contacts"][:1]
    with pytest.raises(StanceError, match="at least 2 contacts, got 1"):
        Stance.from_dict(data)
    data = _two()
    data["contacts"][1]["position"] = [1, 0, 0]
    with pytest.raises(StanceError, match="contact 0: coincides with contact 1") as info:
        Stance.from_dict(data)
    assert info.value.contact == 0


def test_wrench_and_body_are_exclusive_and_linear_constraints_are_checked() -> None:
    data = _two()
    data["body"] = {"mass": 1, "com": [0, 0, 0], "inertia": np.eye(3).tolist()}
    with pytest.raises(StanceFormatError, match="exactly one of wrench and body"):
        Stance.from_dict(data)
    data = _two(linear_constraints={"A": [[1, 0, 0]], "b": [1]})
    with pytest.raises(StanceFormatError, match="3n = 6 columns"):
        Stance.from_dict(data)
    ok = Stance.from_dict(_two(linear_constraints={"A": [[0, 0, 1, 0, 0, 0]], "b": [4]}))
    assert ok.linear_constraints is not None
    assert ok.linear_constraints.violation(np.array([[0, 0, 5], [0, 0, 5]])) == 1.0
    with pytest.raises(StanceFormatError, match="must be a forcedist LinearConstraints"):
        Stance(ok.contacts, wrench=ok.wrench, mu=ok.mu,
               linear_constraints=(np.eye(1, 6), np.ones(1)))  # type: ignore[arg-type]


def test_input_errors_are_value_errors() -> None:
    assert issubclass(StanceError, InputError) and issubclass(StanceError, ValueError)


@settings(derandomize=True, deadline=None, max_examples=40)
@given(stances())
def test_json_round_trip_is_exact(stance: Stance) -> None:
    text = stance.to_json()
    again = Stance.from_json(text)
    assert again.to_json() == text
    np.testing.assert_array_equal(again.wrench, stance.wrench)
    np.testing.assert_array_equal(again.positions, stance.positions)


def _outcome(make: Callable[[], Stance]) -> tuple[object, ...]:
    """What making a stance gives: its error (type, message, contact) or its contents."""
    try:
        s = make()
    except (ValueError, TypeError) as exn:
        return type(exn).__name__, str(exn), getattr(exn, "contact", None)
    assert all(not c.position.flags.writeable and not c.normal.flags.writeable
               for c in s.contacts)
    assert all(type(c.name) is str and (c.mu is None or type(c.mu) is float)
               for c in s.contacts)
    return ("ok", s.to_json(), s.positions.tolist(), s.normals.tolist(), s.mus.tolist())


_DEFECTS = ["none", "nan position", "inf normal", "far position", "long normal", "zero normal",
            "short normal", "bad name", "repeated name", "names short", "bad mu", "big force",
            "big moment", "coincident", "integer names", "normal along y"]


@settings(derandomize=True, deadline=None, max_examples=300)
@given(st.integers(2, 20), st.integers(0, 2**32 - 1), st.sampled_from(_DEFECTS), st.booleans())
def test_from_arrays_is_the_contact_by_contact_construction(n: int, seed: int, defect: str,
                                                            scalar_mu: bool) -> None:
    """from_arrays checks the numbers of all contacts at once: it must give what making
    the contacts one by one gives, the same stance or the same first error."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(0, 1, (n, 3)) * 10 ** rng.uniform(-2, 2)
    nor = np.column_stack([rng.normal(0, 0.3, (n, 2)), np.ones(n)])
    wrench = rng.normal(0, 100, 6)
    names: list = [f"c{i}" for i in range(n)]
    mu: float | np.ndarray = 0.5 if scalar_mu else rng.uniform(0.2, 1.0, n)
    i = int(rng.integers(n))
    if defect == "nan position":
        pos[i, rng.integers(3)] = np.nan
    elif defect == "inf normal":
        nor[i, rng.integers(3)] = -np.inf
    elif defect == "far position":
        pos[i, rng.integers(3)] = rng.choice([1e6, 1.0000001e6])
    elif defect == "long normal":
        nor[i] = [0.0, 0.0, rng.choice([1e6, 1.01e6])]
    elif defect == "zero normal":
        nor[i] = 0.0
    elif defect == "short normal":
        nor[i] = [0.0, 0.0, rng.choice([1e-300, 0.99e-12, 1e-12, 1.01e-12, 2e-12, 2.01e-12])]
    elif defect == "bad name":
        names[i] = rng.choice(["", "x" * 65, "a\nb"])
    elif defect == "repeated name":
        names[i] = names[(i + 1) % n]
    elif defect == "names short":
        names = names[:-1]
    elif defect == "bad mu":
        bad = float(rng.choice([0.0, -1.0, np.nan, 101.0]))
        if scalar_mu:
            mu = bad
        else:
            assert isinstance(mu, np.ndarray)
            mu[i] = bad
    elif defect == "big force":
        wrench[rng.integers(3)] = rng.choice([1e9, 1.0000001e9])
    elif defect == "big moment":
        wrench[3 + rng.integers(3)] = rng.choice([1e15, 2e15])
    elif defect == "coincident":
        scale = max(1.0, float(np.ptp(pos, axis=0).max()))
        pos[(i + 1) % n] = pos[i] + [rng.choice([0.0, 0.999, 1.001, 1.6]) * 1e-9 * scale, 0, 0]
    elif defect == "integer names":
        names = list(range(n))
    elif defect == "normal along y":
        nor[i] = [0.0, -1.0, 0.0]

    def one_by_one() -> Stance:
        if isinstance(mu, np.ndarray):
            contacts = [Contact(nm, p, q, float(m))
                        for nm, p, q, m in zip(names, pos, nor, mu, strict=True)]
            return Stance(tuple(contacts), wrench=wrench)
        contacts = [Contact(nm, p, q) for nm, p, q in zip(names, pos, nor, strict=True)]
        return Stance(tuple(contacts), wrench=wrench, mu=mu)

    expected = _outcome(one_by_one)
    if defect == "names short":  # from_arrays counts the names before making any contact
        expected = ("StanceFormatError", f"names must be {n} contact names (one per contact), "
                    f"got {n - 1}", None)
    assert _outcome(lambda: Stance.from_arrays(pos, nor, mu, wrench, names)) == expected
    if defect == "none":
        assert expected[0] == "ok"


@pytest.mark.parametrize("factor", [0.0, 0.5, 0.999, 1.0, 1.001, 1.2, 1.5, 1.6, 3.0])
def test_coincident_contacts_at_the_tolerance(factor: float) -> None:
    """Contacts within COINCIDENT_TOL of the stance's extent coincide, decided (near the
    tolerance) by the distance contact by contact; far beyond it, one test of all pairs."""
    rng = np.random.default_rng(int(factor * 1000))
    pos = rng.normal(0, 3.0, (6, 3))
    tol = COINCIDENT_TOL * max(1.0, float(np.ptp(pos, axis=0).max()))
    pos[4] = pos[1] + [0.0, factor * tol, 0.0]
    tol = COINCIDENT_TOL * max(1.0, float(np.ptp(pos, axis=0).max()))
    close = [(i, j) for i in range(6) for j in range(i + 1, 6)
             if np.linalg.norm(pos[j] - pos[i]) < tol]
    make = lambda: Stance.from_arrays(pos, [[0, 0, 1]] * 6, 0.5, [0, 0, 10, 0, 0, 0])  # noqa: E731
    if not close:
        make()
        return
    i, j = close[0]
    with pytest.raises(StanceError, match=f"contact {i}: coincides with contact {j} "
                                          rf"\(c{j}\)") as info:
        make()
    assert info.value.contact == i


@pytest.mark.parametrize("length", [0.0, 1e-300, 0.5e-12, 0.999e-12, 1e-12, 1.001e-12,
                                    1.999e-12, 2e-12, 2.001e-12, 1.0])
def test_normal_lengths_at_the_bound(length: float) -> None:
    normal = np.array([0.6, 0.0, 0.8]) * length
    if np.linalg.norm(normal) < MIN_NORMAL_LENGTH:
        with pytest.raises(StanceError, match="normal is zero"):
            Contact("a", [0, 0, 0], normal)
    else:
        assert Contact("a", [0, 0, 0], normal).normal.tolist() == normal.tolist()


_POS = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
_NOR = [[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]]
_WRENCH = [0.0, 0.0, 10.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"positions": "abc"}, "positions must be real numbers.*got 'abc'"),
        ({"positions": [[1, 0, 0], [1, 0]]}, "positions must be real numbers.*ragged"),
        ({"positions": [["1", "0", "0"], ["-1", "0", "0"]]}, "positions must be real numbers"),
        ({"positions": [[1, None, 0], [-1, 0, 0]]}, "positions must be real numbers.*None"),
        ({"positions": [[True, False, False], [False, True, False]]}, "positions .*booleans"),
        ({"normals": "abc"}, "normals must be real numbers"),
        ({"normals": [[0, 0, 1], [0, 0]]}, "normals must be real numbers.*ragged"),
        ({"wrench": "abc"}, "wrench must be real numbers"),
        ({"wrench": [0, 0, [10], 0, 0, 0]}, "wrench must be real numbers.*ragged"),
        ({"mu": "abc"}, "mu must be real numbers"),
        ({"mu": None}, "mu must be real numbers.*got None"),
        ({"mu": 0.5 + 1j}, "mu must be real numbers, got complex"),
        ({"mu": ["a", "b"]}, "mu must be real numbers"),
        ({"names": ["a"]}, "names must be 2 contact names .*got 1"),
        ({"names": ["a", "b", "c"]}, "names must be 2 contact names .*got 3"),
        ({"names": 5}, "names must be a sequence of 2 contact names, got 5"),
        ({"names": "ab"}, "names must be a sequence .*the string 'ab'"),
        ({"names": [None, "b"]}, "name must be a string, got None"),
    ],
)
def test_from_arrays_refuses_what_is_not_its_arrays(overrides: dict[str, Any],
                                                    match: str) -> None:
    args: dict[str, Any] = {"positions": _POS, "normals": _NOR, "mu": 0.5, "wrench": _WRENCH}
    args.update(overrides)
    with pytest.raises(StanceFormatError, match=match):
        Stance.from_arrays(**args)


@pytest.mark.parametrize("field", ["positions", "normals", "mu", "wrench"])
def test_complex_numbers_are_refused_without_a_warning(field: str) -> None:
    args: dict[str, Any] = {"positions": np.array(_POS), "normals": np.array(_NOR),
                            "mu": np.array([0.5, 0.6]), "wrench": np.array(_WRENCH)}
    args[field] = args[field] + 1j
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's ComplexWarning would fail the test
        with pytest.raises(StanceFormatError, match=f"{field} must be real numbers, got complex"):
            Stance.from_arrays(**args)
        with pytest.raises(StanceFormatError, match="wrench must be real numbers, got complex"):
            Stance.from_dict(_two()).with_wrench(np.array(_WRENCH) + 1j)


def test_from_arrays_takes_what_it_took() -> None:
    """Integer arrays, float32, a 0-d mu, a generator of names: the stance as before."""
    expected = Stance.from_dict(_two())
    assert Stance.from_arrays(np.array(_POS, dtype=np.int64), np.array(_NOR, dtype=np.float32),
                              np.float64(0.5), tuple(_WRENCH), names=iter(["a", "b"])) == expected
    assert Stance.from_arrays(_POS, _NOR, np.array(0.5), _WRENCH, names=("a", "b")) == expected
    assert Stance.from_arrays(_POS, _NOR, [0.5, 0.5], _WRENCH).names == ["c0", "c1"]


@pytest.mark.parametrize(("wrench", "match"), [
    ("abc", "wrench must be real numbers.*got 'abc'"),
    ([0, 0, "10", 0, 0, 0], "wrench must be real numbers"),
    (None, "wrench must be real numbers.*got None"),
    ([0, 0, 10, 0, 0], r"wrench must have shape \(6,\)"),
])
def test_with_wrench_refuses_a_bad_wrench(wrench: Any, match: str) -> None:
    with pytest.raises(StanceFormatError, match=match):
        Stance.from_dict(_two()).with_wrench(wrench)


@pytest.mark.parametrize(("contacts", "error", "match"), [
    (None, StanceFormatError, "contacts must be a sequence of Contact, got None"),
    (5, StanceFormatError, "contacts must be a sequence of Contact, got 5"),
    ("ab", StanceError, "contact 0: not a Contact"),
])
def test_contacts_must_be_a_sequence_of_contacts(contacts: Any, error: type,
                                                 match: str) -> None:
    with pytest.raises(error, match=match):
        Stance(contacts, wrench=np.array(_WRENCH), mu=0.5)


@pytest.mark.parametrize("body", ["x", {"mass": 1.0}, 5])
def test_body_must_be_a_rigid_body(body: Any) -> None:
    stance = Stance.from_dict(_two())
    with pytest.raises(StanceFormatError, match="body must be a forcedist RigidBody"):
        Stance(stance.contacts, mu=0.5, body=body)


@pytest.mark.parametrize(("source", "match"), [
    (None, "got NoneType"),
    (5, "got int"),
    ([], "got list"),
    (b"{}", "got bytes: decode the bytes first"),
])
def test_from_json_takes_a_path_or_a_str(source: Any, match: str) -> None:
    with pytest.raises(StanceFormatError, match=f"given as a path or a str.*{match}"):
        Stance.from_json(source)
    with pytest.raises(InputError, match=match):
        read_json_text(source)


def test_from_json_reads_a_path_a_file_name_and_json_text() -> None:
    stance = Stance.from_json(EXAMPLE)
    assert Stance.from_json(str(EXAMPLE)) == stance
    assert Stance.from_json(EXAMPLE.read_text()) == stance


@pytest.mark.parametrize("name", [None, 5, 1.5, b"a"])
def test_a_contact_name_must_be_a_string(name: Any) -> None:
    with pytest.raises(StanceFormatError, match="name must be a string"):
        Contact(name, [0, 0, 0], [0, 0, 1])


def test_the_load_scale_is_the_larger_of_the_force_and_the_moment_over_the_size() -> None:
    """A load that is nearly a pure moment is scaled by its moment (about the centroid) over
    the size, as an exact one is: no jump from |m|/L to a tiny |f| (the solvers' force unit
    would then make the moment 1e12 in solver units); the batch's scale is the same."""
    import forcedist
    from forcedist.model.stance_batch import StanceBatch

    def three(wrench: list[float]) -> Stance:
        return Stance.from_dict({"contacts": [
            {"position": [0.5, 0.5, 0], "normal": [0, 0, 1]},
            {"position": [-0.5, 0.5, 0], "normal": [0, 0, 1]},
            {"position": [0, -0.5, 0], "normal": [0, 0, 1]}], "mu": 0.5, "wrench": wrench})

    pure, nearly = three([0, 0, 0, 1e6, 0, 0]), three([0, 0, 1e-6, 1e6, 0, 0])
    assert nearly.load_scale == pytest.approx(pure.load_scale, rel=1e-9)
    assert pure.load_scale == pytest.approx(1e6 / pure.size)
    heavy = three([0, 0, 1e4, 10.0, 0, 0])
    assert heavy.load_scale == pytest.approx(1e4)
    batch = StanceBatch.from_stances([pure, nearly, heavy])
    np.testing.assert_allclose(batch.load_scale, [s.load_scale for s in (pure, nearly, heavy)],
                               rtol=1e-12)
    # three coplanar feet with upward normals cannot hold a moment about a horizontal axis
    for method in ("min-sum-force", "min-max-force", "min-friction-angle", "feasibility",
                   "max-margin"):
        for friction in ("pyramid", "cone"):
            got = forcedist.solve(nearly, method, friction=friction)
            assert got.status == "infeasible", (method, friction, got.message)
