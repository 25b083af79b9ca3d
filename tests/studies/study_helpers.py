"""Shared helpers of the study-runner tests: a small stance folder and spec writers.

The small study has two stances (the shipped ASV stance and the same feet
under a heavier, sideways load), three formulations (equilibrating, a closed
form; min-max-force with the tie-break; the test LP of ``plugins/study_fakes``)
and two solvers (clarabel and highs), plus ``study-fake-warm``, whose rows
depend on the solves before them in their process (as a warm start does), so
2 x (1 + 2 + 2 + 2) = 14 rows.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from forcedist import Stance

PLUGIN_DIR = Path(__file__).parent / "plugins"
ASV_STANCE = Path(__file__).parents[2] / "forcedist" / "data" / "asv-uneven.json"
SMALL_ROWS = 14

# Spawned worker processes (local pool and Dask) find the plugin module this way.
if str(PLUGIN_DIR) not in sys.path:
    sys.path.insert(0, str(PLUGIN_DIR))
os.environ["PYTHONPATH"] = os.pathsep.join(
    p for p in (str(PLUGIN_DIR), os.environ.get("PYTHONPATH", "")) if p
)


def write_stances(folder: Path, count: int = 2) -> Path:
    """``count`` stance files in ``folder``: the ASV stance, then heavier sideways loads."""
    folder.mkdir(parents=True, exist_ok=True)
    base = Stance.from_json(ASV_STANCE)
    for i in range(count):
        wrench = np.array(base.wrench) * (1.0 + 0.1 * i)
        wrench[:2] += [150.0 * i, -80.0 * i]
        base.with_wrench(wrench).to_json(folder / f"stance-{i}.json")
    return folder


SMALL_FORMULATIONS = """
[[formulations]]
method = "equilibrating"

[[formulations]]
method = "min-max-force"
norms = ["inf"]
options = { tie_break = true }

[[formulations]]
method = "study-fake-lp"

[[formulations]]
method = "study-fake-warm"
"""


def write_spec(tmp: Path, body: str = SMALL_FORMULATIONS, *, name: str = "small",
               stances: int = 2, header: str = "") -> Path:
    """A spec file in ``tmp`` over a folder of ``stances`` stance files."""
    write_stances(tmp / "stances", stances)
    path = tmp / f"{name}.toml"
    path.write_text(
        f'name = "{name}"\nplugins = ["study_fakes"]\nsolvers = ["clarabel", "highs"]\n'
        f"time_limit_s = 30\n{header}\n"
        f'[[cases]]\nname = "pair"\nstances = "stances"\n{body}',
        encoding="utf-8",
    )
    return path


#: Two runs of one spec agree to this relative precision: a cell that a killed run left
#: in flight is solved again one stance at a time (isolated), where the first run warm-
#: started each stance from the one before, and the last bits of the answers differ.
SAME_RTOL = 1e-12
#: ... and to this absolute precision for numbers near zero (a certificate's gap of 2e-17
#: against one of 2e-16: both are rounding).
SAME_ATOL = 1e-14


def _close(a: object, b: object, path: str) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for key in a:
            _close(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), f"{path}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float | int) and not isinstance(b, bool):
        assert abs(a - b) <= SAME_RTOL * max(abs(a), abs(b)) + SAME_ATOL, f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def assert_same_rows(left: pd.DataFrame, right: pd.DataFrame) -> None:
    """Two results tables are the same, timing and versions aside: every column equal,
    floats (and the numbers inside ``extras``) to :data:`SAME_RTOL` relative
    and :data:`SAME_ATOL` absolute."""
    import json

    from forcedist.studies.results import comparable

    a, b = comparable(left), comparable(right)
    pd.testing.assert_frame_equal(a.drop(columns="extras"), b.drop(columns="extras"),
                                  check_exact=False, rtol=SAME_RTOL, atol=SAME_ATOL)
    for i, (x, y) in enumerate(zip(a.extras, b.extras, strict=True)):
        _close(json.loads(x), json.loads(y), f"row {i} extras")
