"""Rows of the results table built from :class:`forcedist.Solutions` arrays, one batch at a time.

A *block* is the rows of one cell (case x variant x repeat), or of some of its
stances: the columns come straight from the batch's arrays (``status``,
``objective``, ``metrics``, ``forces`` (N, n_max, 3)...), per-leg forces are
scattered into the table's leg columns by one index array per case, and the
normal force and friction ratio per leg are computed for the whole batch at
once (as :func:`forcedist.model.metrics.normal_forces` and
:func:`~forcedist.model.metrics.friction_ratios` do for one stance).  The
only per-row Python is the JSON of non-empty ``extras``.  Stances without an
answer (an exception, a crash, the time limit) are failed rows: status
``error``, the reason in ``message``, NaN elsewhere.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyarrow as pa

from forcedist.model.batch import Solutions
from forcedist.model.metrics import LOADED_FRACTION, load_scale
from forcedist.model.solution import jsonable
from forcedist.model.stance import Stance
from forcedist.studies.cases import CaseSource
from forcedist.studies.results import EMPTY, LEG_QUANTITIES, METRIC_COLUMNS, arrow_schema

#: Extras that tell how a worker got the answer, not what it is (see ``build_time_s``).
VOLATILE_EXTRAS = ("cached",)



class Const:
    """A column of one string, ``m`` times (a cell's key columns; a list of them: runs)."""

    __slots__ = ("m", "value")

    def __init__(self, value: str, m: int) -> None:
        self.value, self.m = value, m


Columns = dict[str, Any]  # column -> numpy array or Const


class CaseArrays:
    """A case's per-stance arrays for building rows: keys, loads, leg indices, normals."""

    def __init__(self, case: CaseSource, legs: Sequence[str],
                 stances: Sequence[Stance] | None = None) -> None:
        n = case.n
        self.case = case
        self.stance_id = np.arange(n, dtype=np.int64)
        self.t = np.asarray(case.times, dtype=float)
        self.event = np.asarray(case.events, dtype=object)
        self.event_leg = np.asarray(case.event_legs, dtype=object)
        self.n_support = np.asarray(case.n_support, dtype=np.int64)
        self.legs = list(legs)
        self.load = np.full(n, math.nan)
        if stances is None:
            return
        self.load = np.array([s.load for s in stances])
        n_max = int(self.n_support.max(initial=0))
        column = {leg: j for j, leg in enumerate(self.legs)}
        self.leg_index = np.full((n, n_max), -1, dtype=np.int64)
        self.normals = np.full((n, n_max, 3), math.nan)
        for i, s in enumerate(stances):
            self.leg_index[i, : s.n] = [column.get(name, -1) for name in s.names]
            self.normals[i, : s.n] = s.normals
        with np.errstate(invalid="ignore"):
            self.unit = self.normals / np.linalg.norm(self.normals, axis=2, keepdims=True)
        self.scale = np.array([load_scale(s) for s in stances])


@dataclass
class CellRows:
    """What one cell contributes to a block: its key columns and answers.

    ``solutions`` holds the answers of the stances ``solved`` (a subset of the
    block's rows, same order); every other row is a failed row whose reason is
    ``failed[i]``.  ``keys`` are the cell's constant columns (study, case,
    robot, ..., repeat, solver_version); ``extra_values`` the extra columns'
    values for the solved stances.
    """

    keys: Mapping[str, Any]
    solutions: Solutions | None = None
    solved: np.ndarray | None = None
    failed: Mapping[int, str] = field(default_factory=dict)
    extra_values: Mapping[str, np.ndarray] | None = None


def case_block(arrays: CaseArrays, rows: np.ndarray, cells: Sequence[CellRows],
               extra: Mapping[str, str] | None = None) -> Columns:
    """The columns of the rows ``rows`` (stance indices, ascending) of several cells of
    one case, cell after cell: every array is allocated once for all of them."""
    n, k = len(rows), len(cells)
    m = n * k
    out: Columns = {}
    for name, value in cells[0].keys.items():
        values = [c.keys[name] for c in cells]
        if isinstance(value, str):
            out[name] = [Const(v, n) for v in values]
        else:
            out[name] = np.repeat(np.asarray(values), n)
    for name in ("stance_id", "t", "event", "event_leg", "n_support", "load"):
        out[name] = np.tile(getattr(arrays, name)[rows], k)
    out.update(status=np.full(m, "error", dtype=object), verified=np.zeros(m, dtype=bool),
               objective=np.full(m, math.nan), message=np.full(m, "", dtype=object),
               route=np.full(m, "", dtype=object),
               build_time_s=np.full(m, math.nan), solve_time_s=np.full(m, math.nan),
               extras=np.full(m, "{}", dtype=object),
               extras_times=np.full(m, "{}", dtype=object))
    out.update({name: np.full(m, math.nan) for name in METRIC_COLUMNS})
    # every per-leg column is a contiguous view of one (m, legs, quantities) array
    legs = np.full((m, len(arrays.legs), len(LEG_QUANTITIES)), math.nan, order="F")
    out.update({f"{q}.{leg}": legs[:, j, i] for j, leg in enumerate(arrays.legs)
                for i, q in enumerate(LEG_QUANTITIES)})
    for name, dtype in (extra or {}).items():
        out[name] = _full(m, EMPTY[dtype], dtype)
    for c, cell in enumerate(cells):
        offset = c * n
        for i, reason in cell.failed.items():
            out["message"][offset + np.searchsorted(rows, i)] = reason
        if cell.solutions is not None and cell.solved is not None and len(cell.solved):
            at = offset + np.searchsorted(rows, cell.solved)
            _fill(out, legs, at, arrays, cell.solved, cell.solutions)
            for name, column in (cell.extra_values or {}).items():
                out[name][at] = column
    return out


def block(arrays: CaseArrays, keys: Mapping[str, Any], rows: np.ndarray,
          solutions: Solutions | None = None, solved: np.ndarray | None = None,
          failed: Mapping[int, str] | None = None,
          extra: Mapping[str, str] | None = None,
          extra_values: Mapping[str, np.ndarray] | None = None) -> Columns:
    """The columns of the rows ``rows`` of one cell (see :class:`CellRows`)."""
    return case_block(arrays, rows, [CellRows(keys, solutions, solved, dict(failed or {}),
                                              extra_values)], extra)


def _fill(out: Columns, legs: np.ndarray, at: np.ndarray, arrays: CaseArrays,
          solved: np.ndarray, sols: Solutions) -> None:
    out["status"][at] = sols.status.astype(object)
    out["verified"][at] = sols.verified
    out["route"][at] = sols.solver.astype(object)
    out["objective"][at] = _finite(sols.objective)
    if len(sols.messages):
        out["message"][at] = [m or "" for m in sols.messages]
    out["build_time_s"][at] = sols.build_time_s
    out["solve_time_s"][at] = sols.solve_time_s
    for name in METRIC_COLUMNS:
        if name in sols.metrics:
            out[name][at] = _finite(sols.metrics[name])
    if any(sols.extras):
        pairs = [split_extras(e or {}) for e in sols.extras]
        out["extras"][at] = to_json_many([s for s, _ in pairs])
        if any(t for _, t in pairs):
            out["extras_times"][at] = to_json_many([t for _, t in pairs])
    n_max = arrays.leg_index.shape[1]
    F = np.full((len(solved), n_max, 3), math.nan)
    k = min(n_max, sols.forces.shape[1])
    F[:, :k] = sols.forces[:, :k]
    normals, unit = arrays.normals[solved], arrays.unit[solved]
    fn = np.einsum("ijk,ijk->ij", F, normals)
    along = np.einsum("ijk,ijk->ij", F, unit)
    tangential = np.linalg.norm(F - along[..., None] * unit, axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        loaded = along > LOADED_FRACTION * arrays.scale[solved][:, None]
        eps = _finite(np.where(loaded, tangential / along, math.nan))
    index = arrays.leg_index[solved]
    r, c = np.nonzero(index >= 0)
    for k, values in enumerate((F[..., 0], F[..., 1], F[..., 2], fn, eps)):
        legs[at[r], index[r, c], k] = values[r, c]


def to_table(blocks: Sequence[Columns], columns: Mapping[str, str]) -> pa.Table:
    """Blocks as one Arrow table of the declared schema (column order of ``columns``).

    The arrays are built from their buffers: ``pyarrow.array`` would import pandas,
    which a worker process has no other use for.
    """
    schema = arrow_schema(columns)
    arrays = [_arrow([b[f.name] for b in blocks], f.type) for f in schema]
    return pa.Table.from_arrays(arrays, schema=schema)


_NUMPY = {pa.float64(): np.float64, pa.int64(): np.int64, pa.bool_(): np.bool_}


def _arrow(parts: Sequence[Any], kind: pa.DataType) -> pa.Array:
    if pa.types.is_string(kind):
        return _strings(parts)
    values = np.concatenate(parts) if len(parts) != 1 else parts[0]
    values = np.ascontiguousarray(values, dtype=_NUMPY[kind])
    if kind == pa.bool_():
        bits = np.packbits(values.astype(np.bool_), bitorder="little")
        return pa.Array.from_buffers(kind, len(values), [None, pa.py_buffer(bits)])
    return pa.Array.from_buffers(kind, len(values), [None, pa.py_buffer(values)])


def _strings(parts: Sequence[Any]) -> pa.Array:
    """A string array from Const runs and arrays of str, through its offsets and bytes."""
    lengths, data = [], []
    flat = [q for p in parts for q in (p if isinstance(p, list) else (p,))]
    for part in flat:
        if isinstance(part, Const):
            raw = part.value.encode()
            lengths.append(np.full(part.m, len(raw), dtype=np.int64))
            data.append(raw * part.m)
        else:
            encoded = [str(v).encode() for v in part]
            lengths.append(np.fromiter(map(len, encoded), dtype=np.int64, count=len(encoded)))
            data.append(b"".join(encoded))
    sizes = np.concatenate(lengths) if lengths else np.zeros(0, dtype=np.int64)
    offsets = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offsets[1:])
    if offsets[-1] >= 2**31:
        raise ValueError("a string column of more than 2 GB in one chunk")
    return pa.StringArray.from_buffers(len(sizes), pa.py_buffer(offsets.astype(np.int32)),
                                       pa.py_buffer(b"".join(data)))


def split_extras(extras: dict[str, Any], prefix: str = ""
                 ) -> tuple[dict[str, Any], dict[str, float]]:
    """Extras without what depends on the run (timings at any depth, ``cached``), and those
    timings by dotted path (the ``extras_times`` column): the table must be the same,
    timing aside, however the tasks were spread over workers."""
    stable: dict[str, Any] = {}
    times: dict[str, float] = {}
    for key, value in extras.items():
        path = f"{prefix}{key}"
        if key.endswith("_time_s") and isinstance(value, int | float):
            times[path] = float(value)
        elif isinstance(value, dict):
            stable[key], inner = split_extras(value, f"{path}.")
            times.update(inner)
        elif key not in VOLATILE_EXTRAS or prefix:
            stable[key] = value
    return stable, times


_ENCODER = json.JSONEncoder(sort_keys=True, allow_nan=False,
                            default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v))


#: Between two items of one encoded list: a string no extras hold (JSON escapes the NULs).
_MARK = "\x00row\x00"
_SPLIT = ', "\\u0000row\\u0000", '


def to_json_many(values: Sequence[dict[str, Any]]) -> list[str]:
    """:func:`to_json` of each value, in one call of the encoder for the batch."""
    if len(values) < 2:
        return [to_json(v) for v in values]
    items: list[Any] = [_MARK] * (2 * len(values) - 1)
    items[::2] = values
    try:
        parts = _ENCODER.encode(items)[1:-1].split(_SPLIT)
    except ValueError:  # a NaN or an infinity somewhere
        return [to_json(v) for v in values]
    if len(parts) != len(values):  # the mark in a value: cannot happen, but then be exact
        return [to_json(v) for v in values]
    return parts


def to_json(value: dict[str, Any]) -> str:
    """Extras as sorted JSON: numpy values as lists and numbers, non-finite floats as null."""
    try:
        return _ENCODER.encode(value)
    except ValueError:  # a NaN or an infinity somewhere: the slow, exact way
        return json.dumps(jsonable(value), sort_keys=True)


def _finite(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.where(np.isfinite(x), x, math.nan)


def _full(m: int, value: Any, dtype: str | None = None) -> np.ndarray:
    if dtype == "str" or isinstance(value, str):
        return np.full(m, value, dtype=object)
    if dtype == "bool" or isinstance(value, bool | np.bool_):
        return np.full(m, bool(value), dtype=bool)
    if dtype == "int64" or isinstance(value, int | np.integer):
        return np.full(m, int(value), dtype=np.int64)
    return np.full(m, float(value))
