"""The stance's derived arrays and the foot frames, against their straightforward formulas.

:class:`~forcedist.model.stance.Stance` builds its cached arrays with few numpy calls
(index arrays made once per contact count, Python floats for a few contacts), and
:func:`~forcedist.model.frames.foot_axes` works on Python floats up to
:data:`~forcedist.model.frames.SCALAR_NORMALS` normals.  Here each is held to the
formula it replaces, on random stances of 2 to 64 contacts (both sides of that
switch), with normals along ŷ (the frames' fallback) and zero coordinates:

* bit for bit (the same floating point operations in the same order): centroid,
  arms, moment rows, verification matrix, centroid wrench, the friction
  coefficients and the foot axes (Python floats against the array code);
* the stance size to 1e-15 relative (Python floats sum the three squares in their
  own order, numpy's einsum in its own);
* the foot axes against the cross products of :func:`foot_frames` to 1e-15.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forcedist.model.frames import SCALAR_NORMALS, foot_axes, foot_frames
from forcedist.model.stance import Stance


def _bits(a: object) -> np.ndarray:
    """The float64 bit patterns of an array (so that -0.0 and 0.0 differ)."""
    return np.ascontiguousarray(np.asarray(a, dtype=float)).view(np.int64)


def _same_bits(a: object, b: object) -> bool:
    return np.shape(a) == np.shape(b) and np.array_equal(_bits(a), _bits(b))


def _random_normals(rng: np.random.Generator, n: int) -> np.ndarray:
    raw = np.column_stack([rng.normal(0, 0.5, (n, 2)), np.abs(rng.normal(1, 0.5, n)) + 1e-3])
    for i in np.flatnonzero(rng.random(n) < 0.1):  # along ±ŷ: the frames' fallback
        raw[i] = [0.0, rng.choice([-1.0, 1.0]), 0.0]
    return raw


@st.composite
def random_stances(draw: st.DrawFn) -> Stance:
    """Stances of 2 to 64 contacts at scales from a millimetre to a kilometre."""
    n = draw(st.integers(2, 64))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = 10.0 ** rng.uniform(-3, 3)
    pos = rng.normal(0, scale, (n, 3)) + rng.normal(0, scale * 10 ** rng.uniform(-1, 2), 3)
    if rng.random() < 0.3:
        pos[:, rng.integers(3)] = 0.0  # a coordinate zero throughout: signed zeros
    wrench = rng.normal(0, 1000.0, 6)
    mu: float | np.ndarray = float(rng.uniform(0.2, 1.0))
    if rng.random() < 0.5:
        mu = rng.uniform(0.2, 1.0, n)
    return Stance.from_arrays(pos, _random_normals(rng, n), mu, wrench)


def _skew(a: list[float]) -> np.ndarray:
    x, y, z = a
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@settings(derandomize=True, deadline=None, max_examples=300)
@given(random_stances())
def test_derived_arrays_match_their_formulas(stance: Stance) -> None:
    n = stance.n
    pos = stance.positions
    centroid = pos.sum(axis=0) / n
    assert _same_bits(stance.centroid, centroid)
    arms = pos - centroid
    assert _same_bits(stance.arms, arms)
    size = math.sqrt(float(np.einsum("ij,ij->i", arms, arms).max()))
    assert stance.size == pytest.approx(size, rel=1e-15, abs=0.0)
    assert _same_bits(stance.axes, foot_axes(stance.normals))
    moment_rows = np.hstack([_skew(a) for a in arms.tolist()])
    assert _same_bits(stance.moment_rows, moment_rows)
    blocks = np.zeros((3 * n, 3 * n))
    for i in range(n):
        blocks[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = stance.axes[i]
    matrix = np.vstack([np.tile(np.eye(3), n), moment_rows, blocks])
    assert _same_bits(stance.verification_matrix, matrix)
    assert stance.wrench is not None
    f = stance.wrench[:3]
    assert _same_bits(stance.centroid_wrench,
                      np.concatenate([f, stance.wrench[3:] - np.cross(centroid, f)]))
    assert stance.mu_list == [float(m) for m in stance.mus]
    assert all(type(m) is float for m in stance.mu_list)
    for name in ("axes", "moment_rows", "verification_matrix"):
        assert not getattr(stance, name).flags.writeable, name


def test_cached_arrays_are_computed_once_and_kept_apart() -> None:
    """Stances of one contact count share index arrays and a template, never their values."""
    stance = Stance.from_arrays([[1, 0, 0], [-1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, 0.5,
                                [0, 0, 10, 0, 0, 0])
    first = stance.verification_matrix
    kept = first.copy()
    assert stance.verification_matrix is first and "verification_matrix" in stance.__dict__
    assert "Length scale" in (Stance.__dict__["size"].__doc__ or "")
    other = Stance.from_arrays([[2, 0, 0], [-2, 0, 0], [0, 2, 0]], [[0, 0, 1]] * 3, 0.5,
                               [0, 0, 10, 0, 0, 0])
    assert _same_bits(other.moment_rows, 2 * stance.moment_rows)
    assert _same_bits(other.verification_matrix[3:6], 2 * first[3:6])
    assert _same_bits(stance.verification_matrix, kept)


def _axes_formula(n: np.ndarray) -> np.ndarray:
    """The foot axes as the array code has computed them (x = (nz, 0, -nx)/s, ...)."""
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    s = np.sqrt(nx * nx + nz * nz)
    inv = 1.0 / s
    out = np.empty((len(n), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = nz * inv, 0.0, -nx * inv
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = -nx * ny * inv, s, -ny * nz * inv
    out[:, 2, :] = n
    return out


@settings(derandomize=True, deadline=None, max_examples=300)
@given(st.integers(0, 40), st.integers(0, 2**32 - 1), st.booleans())
def test_foot_axes_match_the_array_formula_and_the_cross_products(
        n: int, seed: int, along_y: bool) -> None:
    rng = np.random.default_rng(seed)
    raw = _random_normals(rng, n) if along_y else np.column_stack(
        [rng.normal(0, 0.5, (n, 2)), np.abs(rng.normal(1, 0.5, n)) + 1e-3])
    unit = raw / np.linalg.norm(raw, axis=1, keepdims=True)
    axes = foot_axes(unit)
    assert axes.shape == (n, 3, 3)
    frames = np.transpose(foot_frames(unit), (0, 2, 1))
    np.testing.assert_allclose(axes, frames, rtol=0, atol=1e-15)
    s = np.hypot(unit[:, 0], unit[:, 2])
    if n and s.min() >= 1e-9:
        assert _same_bits(axes, _axes_formula(unit))
    # the Python floats (up to SCALAR_NORMALS rows) and the array code agree to the bit:
    # the same rows repeated past the switch take the array code
    if n:
        many = np.tile(unit, (SCALAR_NORMALS // n + 1, 1))
        assert len(many) > SCALAR_NORMALS
        assert _same_bits(foot_axes(many)[:n], axes)
