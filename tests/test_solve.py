"""forcedist.solve's front door: a call's arguments checked once (checked_call), the same
answers and the same errors each time."""

from __future__ import annotations

import importlib

import pytest

import forcedist
from forcedist.bench.stances import asv_six
from forcedist.errors import InputError, OptionError, UnknownFrictionError, UnknownMethodError
from forcedist.formulations.base import get_formulation
from forcedist.model.friction import get_friction

front = importlib.import_module("forcedist.solve")


def test_a_checked_call_is_found_again() -> None:
    """The same formulation and friction model, the first time and the next."""
    front._CHECKED.clear()
    first = front.checked_call("min-max-force", "cone", None, {"norm": "inf"})
    assert first == (get_formulation("min-max-force"), get_friction("cone"))
    assert len(front._CHECKED) == 1
    again = front.checked_call("min-max-force", "cone", None, {"norm": "2"})
    assert again == first and all(a is b for a, b in zip(again, first, strict=True))
    model = get_friction("polyhedral-8")
    assert front.checked_call("min-sum-force", model, "native:highs", {})[1] is model


@pytest.mark.parametrize(("args", "error"), [
    (("no-such-method", None, None, {}), UnknownMethodError),
    (("pseudo-inverse", None, "native:daqp", {}), InputError),
    (("min-max-force", "no-such-friction", None, {}), UnknownFrictionError),
    (("min-max-force", None, None, {"no_such_option": 1}), OptionError),
])
def test_bad_arguments_raise_every_time(args: tuple[object, ...], error: type) -> None:
    """What raises is never kept: the second call raises as the first."""
    for _ in range(2):
        with pytest.raises(error):
            front.checked_call(*args)
    stance = asv_six()
    method, friction, solver, options = args
    with pytest.raises(error):
        forcedist.solve(stance, method, friction=friction, solver=solver, **options)
    with pytest.raises(error):
        forcedist.solve_many([stance], method, friction=friction, solver=solver, **options)


def test_the_memo_is_bounded_and_unhashable_arguments_are_checked_each_time() -> None:
    front._CHECKED.clear()
    methods = ("min-max-force", "min-sum-force", "feasibility", "min-norm-friction", "max-margin")
    for method in methods:
        for k in range(3, 65):
            front.checked_call(method, f"polyhedral-{k}", None, {})
            assert len(front._CHECKED) <= front.CHECKED_CALLS
    assert len(methods) * 62 > front.CHECKED_CALLS

    class Unhashable(type(get_friction("pyramid"))):  # type: ignore[misc]
        __hash__ = None  # type: ignore[assignment]

    model = object.__new__(Unhashable)
    model.__dict__.update(get_friction("pyramid").__dict__)
    before = len(front._CHECKED)
    assert front.checked_call("min-max-force", model, None, {})[1] is model
    assert len(front._CHECKED) == before
