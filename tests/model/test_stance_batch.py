"""StanceBatch's validation: the arrays it is given and the stance format's rules."""

from __future__ import annotations

import re
import warnings
from typing import Any

import numpy as np
import pytest

import forcedist
from forcedist import Stance
from forcedist.errors import StanceError, StanceFormatError
from forcedist.model.stance import Contact
from forcedist.model.stance_batch import StanceBatch

ST = Stance.from_json(forcedist.data.path("asv-uneven.json"))
P = np.stack([ST.positions] * 3)
N = np.stack([ST.normals] * 3)
W = np.stack([ST.wrench] * 3)
MUS = np.full((3, ST.n), 0.5)


def _names(first: Any) -> list[Any]:
    return [first, *ST.names[1:]]


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"positions": "abc"}, "positions must be real numbers.*got 'abc'"),
        ({"positions": [[[1, 2, 3]], [[1, 2]]]}, "positions must be real numbers.*ragged"),
        ({"positions": P.astype(str)}, "positions must be real numbers"),
        ({"normals": "abc"}, "normals must be real numbers"),
        ({"normals": [[[0, 0, 1]], [[0, 0]]]}, "normals must be real numbers.*ragged"),
        ({"wrenches": "abc"}, "wrenches must be real numbers"),
        ({"wrenches": [[0, 0, 1, 0, 0, 0], [0]]}, "wrenches must be real numbers.*ragged"),
        ({"mu": "abc"}, "mu must be real numbers"),
        ({"mu": None}, "mu must be real numbers.*got None"),
        ({"mu": 0.5 + 1j}, "mu must be real numbers, got complex"),
        ({"names": 5}, "names must be a sequence of 5 contact names, got 5"),
        ({"names": None}, "names must be a sequence of 5 contact names, got None"),
        ({"names": "abcde"}, "names must be a sequence .*the string 'abcde'"),
        ({"names": ["a"]}, "names must be 5 contact names .*got 1"),
        ({"names": ["a"] * 5}, "names must be 5 distinct contact names"),
    ],
)
def test_from_arrays_refuses_what_is_not_its_arrays(overrides: dict[str, Any],
                                                    match: str) -> None:
    args: dict[str, Any] = {"positions": P, "normals": N, "mu": 0.5, "wrenches": W}
    args.update(overrides)
    with pytest.raises(StanceFormatError, match=match):
        StanceBatch.from_arrays(**args)


@pytest.mark.parametrize("field", ["positions", "normals", "mus", "wrenches",
                                   "max_normal_forces"])
def test_complex_numbers_are_refused_without_a_warning(field: str) -> None:
    args: dict[str, Any] = {"positions": P, "normals": N, "mus": MUS, "wrenches": W,
                            "max_normal_forces": np.full((3, ST.n), 1e4)}
    args[field] = args[field] + 1j
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's ComplexWarning would fail the test
        with pytest.raises(StanceFormatError, match=f"{field} must be real numbers, got complex"):
            StanceBatch(**args)
        if field in ("positions", "normals", "wrenches"):
            args = {"positions": P, "normals": N, "mu": 0.5, "wrenches": W}
            args[field] = args[field] + 1j
            with pytest.raises(StanceFormatError, match=f"{field} must be real numbers"):
                StanceBatch.from_arrays(**args)


@pytest.mark.parametrize(("names", "match"), [
    (None, "names must be a sequence of 5 contact names, got None"),
    (5, "names must be a sequence of 5 contact names, got 5"),
])
def test_names_must_be_a_sequence(names: Any, match: str) -> None:
    with pytest.raises(StanceFormatError, match=match):
        StanceBatch(P, N, MUS, W, names=names)


@pytest.mark.parametrize(("name", "match"), [
    ("", "name must have 1 to 64 characters, got 0"),
    ("a\n", "name must be printable"),
    ("x" * 100, "name must have 1 to 64 characters, got 100"),
    (0, "name must be a string, got 0"),
    (None, "name must be a string, got None"),
])
def test_names_are_checked_as_a_stance_checks_them(name: Any, match: str) -> None:
    with pytest.raises(StanceFormatError, match=match):
        Stance.from_arrays(ST.positions, ST.normals, 0.5, ST.wrench, _names(name))
    with pytest.raises(StanceFormatError, match=f"contact 0: {match}"):
        StanceBatch.from_arrays(P, N, 0.5, W, names=_names(name))
    with pytest.raises(StanceFormatError, match=f"contact 0: {match}"):
        StanceBatch(P, N, MUS, W, names=tuple(_names(name)))


@pytest.mark.parametrize("limit", [1e10, 1.0000001e9, 1e300])
def test_normal_force_limits_within_the_stance_format_limit(limit: float) -> None:
    with pytest.raises(StanceError, match="beyond the limit 1e[+]09 N") as info:
        Contact("a", [0, 0, 0], [0, 0, 1], 0.5, limit)
    limits = np.full((3, ST.n), np.inf)
    limits[1, 2] = limit
    with pytest.raises(StanceError, match=re.escape(f"stance 1: contact 2: {info.value}")):
        StanceBatch(P, N, MUS, W, max_normal_forces=limits)


def test_normal_force_limits_at_the_limit_and_none_are_kept() -> None:
    limits = np.full((3, ST.n), np.inf)
    limits[1, 2] = 1e9
    batch = StanceBatch(P, N, MUS, W, max_normal_forces=limits)
    assert batch.max_normal_forces is not None
    assert batch.max_normal_forces[1, 2] == 1e9
    assert batch.stance(1).contacts[2].max_normal_force == 1e9
    assert batch.stance(0).contacts[2].max_normal_force is None


@pytest.mark.parametrize(("stances", "match"), [
    ([ST, None], "stance 1 is not a Stance, got NoneType"),
    (["abc"], "stance 0 is not a Stance, got str"),
    ("abc", "from_stances takes a sequence of Stance, got str"),
    (ST, "got one Stance: wrap it in a list"),
    (5, "from_stances takes a sequence of Stance, got int"),
    (None, "from_stances takes a sequence of Stance, got NoneType"),
])
def test_from_stances_takes_a_sequence_of_stances(stances: Any, match: str) -> None:
    with pytest.raises(StanceFormatError, match=match):
        StanceBatch.from_stances(stances)


def test_from_stances_takes_a_generator_as_a_list() -> None:
    batch = StanceBatch.from_stances(s for s in [ST, ST])
    expected = StanceBatch.from_stances([ST, ST])
    assert len(batch) == 2 and batch.names == expected.names
    np.testing.assert_array_equal(batch.positions, expected.positions)
    np.testing.assert_array_equal(batch.wrenches, expected.wrenches)
    with pytest.raises(StanceError, match="at least one stance"):
        StanceBatch.from_stances(iter([]))


def test_valid_arrays_make_the_batch_they_made() -> None:
    """Integer positions, a list of names, the default names: the batch as before."""
    batch = StanceBatch.from_arrays(P, N, 0.5, W, names=list(ST.names))
    assert batch.names == tuple(ST.names)
    assert batch.stance(0) == Stance.from_arrays(ST.positions, ST.normals, [0.5] * ST.n,
                                                 ST.wrench, ST.names)
    assert StanceBatch.from_arrays(P, N, 0.5, W).names == tuple(f"c{i}" for i in range(ST.n))
    whole = StanceBatch.from_arrays(np.round(P * 100).astype(int), N, [0.4, 0.5, 0.6], W)
    assert whole.positions.dtype == float and whole.mus[2].tolist() == [0.6] * ST.n
