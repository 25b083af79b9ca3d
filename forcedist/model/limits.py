"""The stance format's limits, and the checks of the numbers a stance is made of.

A stance file is read by a program that cannot ask its author what was meant, so
every number is checked for its type (a JSON number: no string, no boolean, no
null), its shape and its magnitude before anything is computed with it.  The
limits are generous for walking vehicles and grasps and keep every product the
formulations form (forces times lever arms, squared forces) far from floating
point overflow, so that no solve meets an ``inf`` or a numpy warning.
``docs/stance-format.md`` (section *Limits*) lists them; a test keeps that list
and this module in step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from forcedist.errors import StanceError, StanceFormatError

#: Largest stance file (bytes).
MAX_FILE_BYTES = 16 * 2**20
#: Most contacts in a stance: a hexapod on soles of four corners needs 24, a grasp a few.
#: The pairwise formulations grow fast with it (method (b) under the cone builds n (n - 1)
#: / 2 interaction terms: 0.5 GB at 64 contacts, 1.5 GB at 96, beyond the machine at 256).
MAX_CONTACTS = 64
#: Most rows of ``linear_constraints``.
MAX_CONSTRAINT_ROWS = 4096
#: Longest contact name (characters).
MAX_NAME_LENGTH = 64

#: Limits on magnitudes: ``(largest |value|, unit)`` per quantity.
LIMITS: dict[str, tuple[float, str]] = {
    "length": (1e6, "m"),              # positions, body.com
    "normal": (1e6, ""),               # components of a (non-unit) normal
    "force": (1e9, "N"),               # wrench force components, max_normal_force
    "moment": (1e15, "N m"),           # wrench moment components (about the origin)
    "mu": (100.0, ""),                 # friction coefficients
    "constraint_row": (1e6, ""),       # entries of linear_constraints.A
    "constraint_bound": (1e15, ""),    # entries of linear_constraints.b
    "mass": (1e7, "kg"),
    "inertia": (1e9, "kg m^2"),
    "rate": (1e3, "SI"),               # body angular velocity and (angular) accelerations
    "gravity": (1e3, "m/s^2"),
}

#: The smallest normal length that is not "zero".
MIN_NORMAL_LENGTH = 1e-12


def _limit(kind: str) -> str:
    bound, unit = LIMITS[kind]
    return f"{bound:g}{' ' + unit if unit else ''}"


def _beyond(x: Any, kind: str) -> str:
    """A value beyond a limit, with the digits that show it is."""
    text = f"{float(x):g}"
    return repr(float(x)) if text == f"{LIMITS[kind][0]:g}" else text


def _is_number(x: Any) -> bool:
    return (isinstance(x, (int, float, np.integer, np.floating))
            and not isinstance(x, (bool, np.bool_)))


def _bad_leaf(value: Any, depth: int) -> tuple[str, Any] | None:
    """The first leaf that is not a number ("type") or nests too deep ("shape"), if any."""
    stack = [(value, 0)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, np.ndarray):
            v = v.tolist() if v.dtype.kind not in "fiu" else None
            if v is None:
                continue
        if isinstance(v, (list, tuple)):
            if d >= depth:
                return "shape", v
            stack.extend((x, d + 1) for x in reversed(v))
        elif not _is_number(v):
            return "type", v
    return None


def _shape_text(shape: Sequence[int | str]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def numbers(value: Any, shape: Sequence[int | str], what: str, kind: str | None,
            contact: int | None = None) -> NDArray[np.float64]:
    """A read-only float array checked for type, shape, finiteness and magnitude.

    Parameters
    ----------
    value
        Nested lists of numbers (as JSON gives them) or an array of a numeric dtype.
    shape
        The expected shape; a name (``"k"``) for a free dimension.
    what
        Name of the field, for the message (``"position"``, ``"body.com"``).
    kind
        Key of :data:`LIMITS` bounding every entry's magnitude (``None``: finite only).
    contact
        Index of the contact the field belongs to, if any.

    Raises
    ------
    StanceFormatError
        Not numbers, or the wrong shape.
    StanceError
        Non-finite entries, or an entry beyond the limit.
    """
    if isinstance(value, np.ndarray) and value.dtype.kind not in "fiuO":
        raise StanceFormatError(f"{what} must be numbers of shape {_shape_text(shape)}, "
                                f"got an array of {value.dtype}", contact)
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise StanceFormatError(f"{what} must be a list of numbers of shape "
                                f"{_shape_text(shape)}, got {_short(value)}", contact)
    # an array of numbers has no leaf to look at (the walk would return at once)
    numeric = isinstance(value, np.ndarray) and value.dtype.kind in "fiu"
    bad = None if numeric else _bad_leaf(value, len(shape))
    if bad is not None and bad[0] == "type":
        raise StanceFormatError(f"{what} must be numbers of shape {_shape_text(shape)} (JSON "
                                f"numbers: not strings, booleans or null), got "
                                f"{_short(bad[1])}", contact)
    if bad is not None:
        raise StanceFormatError(f"{what} must have shape {_shape_text(shape)}, it nests deeper",
                                contact)
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exn:
        reason = "out of range" if isinstance(exn, OverflowError) else "a ragged list"
        raise StanceFormatError(f"{what} must be numbers of shape {_shape_text(shape)}, "
                                f"got {reason}", contact) from exn
    if not _fits(a.shape, shape):
        raise StanceFormatError(f"{what} must have shape {_shape_text(shape)}, got {a.shape}",
                                contact)
    if a.size:
        # the largest magnitude is NaN or infinite exactly when an entry is
        top = float(np.maximum.reduce(np.abs(a), axis=None))
        if not math.isfinite(top):
            raise StanceError(f"{what} has non-finite values", contact)
        if kind is not None and top > LIMITS[kind][0]:
            raise StanceError(f"{what} has a value of magnitude {_beyond(top, kind)}, "
                              f"beyond the limit {_limit(kind)} (docs/stance-format.md, Limits)",
                              contact)
    a.setflags(write=False)
    return a


def _fits(dims: tuple[int, ...], shape: Sequence[int | str]) -> bool:
    """Whether an array's shape is ``shape`` (a name in it matches any length)."""
    if len(dims) != len(shape):
        return False
    for s, d in zip(shape, dims, strict=True):
        if s != d and isinstance(s, int):
            return False
    return True


def number(value: Any, what: str, kind: str, contact: int | None = None, *,
           positive: bool = True) -> float:
    """A finite number within ``LIMITS[kind]``, strictly positive unless ``positive=False``."""
    if not _is_number(value):
        raise StanceFormatError(f"{what} must be a JSON number (not a string, boolean or "
                                f"null), got {_short(value)}", contact)
    try:
        x = float(value)
    except OverflowError as exn:
        raise StanceError(f"{what} is out of range", contact) from exn
    if not math.isfinite(x) or (positive and x <= 0):
        qualifier = "positive and finite" if positive else "finite"
        raise StanceError(f"{what} must be {qualifier}, got {value!r}", contact)
    if abs(x) > LIMITS[kind][0]:
        raise StanceError(f"{what} = {_beyond(x, kind)} is beyond the limit {_limit(kind)} "
                          "(docs/stance-format.md, Limits)", contact)
    return x


def contact_name(value: Any, contact: int | None = None) -> str:
    """A contact name: a string of 1 to :data:`MAX_NAME_LENGTH` printable characters."""
    if not isinstance(value, str):
        raise StanceFormatError(f"name must be a string, got {_short(value)}", contact)
    if not 1 <= len(value) <= MAX_NAME_LENGTH:
        raise StanceFormatError(f"name must have 1 to {MAX_NAME_LENGTH} characters, "
                                f"got {len(value)}", contact)
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as exn:
        raise StanceFormatError("name is not valid Unicode (a lone surrogate)", contact) from exn
    if not value.isprintable():
        raise StanceFormatError(f"name must be printable (no control characters), "
                                f"got {value!r}", contact)
    return str(value)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
