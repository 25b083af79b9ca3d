"""forcedist.solve's front door: a call's arguments checked once (checked_call), the same
answers and the same errors each time."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import forcedist
from forcedist.bench.stances import asv_six
from forcedist.errors import (
    InputError,
    OptionError,
    StanceError,
    UnknownFrictionError,
    UnknownMethodError,
)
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


@pytest.mark.parametrize(("method", "name", "taken", "refused"), [
    ("min-max-force", "tie_break", True, (1, 1.0)),
    ("min-max-force", "tie_break", False, (0, 0.0)),
    ("feasibility", "margin", True, (1,)),
])
def test_an_option_value_is_checked_whatever_came_before(
        method: str, name: str, taken: bool, refused: tuple[object, ...]) -> None:
    """1, 1.0 and True are one key in a dict, not one option: a value the option refuses
    is refused after the value it takes was solved (the memos key on the values' types),
    by solve and solve_many alike."""
    stance = asv_six()
    assert forcedist.solve(stance, method, **{name: taken}).status == "optimal"
    forcedist.solve_many([stance] * 3, method, **{name: taken})
    for value in refused:
        with pytest.raises(OptionError, match=f"{name} must be true or false"):
            forcedist.solve(stance, method, **{name: value})
        with pytest.raises(OptionError, match=f"{name} must be true or false"):
            forcedist.solve_many([stance] * 3, method, **{name: value})


def test_names_and_tolerances_of_the_wrong_type_are_input_errors() -> None:
    """A list for a method or a route, tolerances that are not Tolerances, Tolerances that
    are not finite positive numbers: InputErrors that say so (not a TypeError from a
    dict or an AttributeError from the verification)."""
    from forcedist.model.solution import Tolerances

    stance = asv_six()
    with pytest.raises(InputError, match="method must be a str"):
        forcedist.solve(stance, ["min-max-force"])  # type: ignore[arg-type]
    with pytest.raises(InputError, match="solver must be a str"):
        forcedist.solve(stance, "min-max-force", solver=["highs"])  # type: ignore[arg-type]
    for bad in (1, "x", {}, [1e-6], True):
        for call in (forcedist.solve, forcedist.solve_many):
            arg = stance if call is forcedist.solve else [stance]
            with pytest.raises(InputError, match="tolerances must be a forcedist Tolerances"):
                call(arg, "pseudo-inverse", tolerances=bad)  # type: ignore[operator]
    for value in ("x", None, [1e-6], float("nan"), float("inf"), 0.0, -1e-6, True):
        with pytest.raises(InputError, match="Tolerances.residual must be"):
            Tolerances(residual=value)  # type: ignore[arg-type]
    assert Tolerances(residual=1, force=np.float64(1e-5)) == Tolerances(1.0, 1e-5)
    loose = Tolerances(residual=1e-3)
    assert forcedist.solve(stance, "min-max-force", tolerances=loose).status == "optimal"


def test_solve_many_refuses_what_is_not_a_sequence_of_stances() -> None:
    stance = asv_six()
    for bad in (None, 5, stance, "stances"):
        with pytest.raises(InputError, match="stances must be a sequence of forcedist.Stance"):
            forcedist.solve_many(bad, "min-max-force")  # type: ignore[arg-type]
    with pytest.raises(InputError, match=r"stances\[1\] must be a forcedist.Stance"):
        forcedist.solve_many([stance, "x"], "min-max-force")  # type: ignore[list-item]
    assert len(forcedist.solve_many(iter([stance, stance]), "min-max-force")) == 2


def test_a_stance_the_method_cannot_handle_is_an_error_row_in_a_small_group_too() -> None:
    """solve_many's one-by-one path: the stance's StanceError is its row's error, as in a
    batch, also where the short path raises it (a zero wrench under interaction-lp)."""
    stance = asv_six()
    zero = stance.with_wrench(np.zeros(6))
    with pytest.raises(StanceError):
        forcedist.solve(zero, "interaction-lp")
    for count in (1, 2, 100):
        got = forcedist.solve_many([stance] * count + [zero], "interaction-lp")
        assert list(got.status[:-1]) == [forcedist.solve(stance, "interaction-lp").status] * count
        assert got.status[-1] == "error" and got.messages[-1]


def test_an_empty_solver_name_is_an_unknown_route_not_the_default() -> None:
    from forcedist.errors import UnknownSolverError

    for call in (forcedist.solve, forcedist.solve_many):
        arg = asv_six() if call is forcedist.solve else [asv_six()]
        with pytest.raises(UnknownSolverError, match="unknown solver ''"):
            call(arg, "min-max-force", solver="")  # type: ignore[operator]
