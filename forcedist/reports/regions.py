"""Support regions in the report: the study's first case, its walk rebuilt at render time.

The region figures need the stances, which the results table does not hold:
the walk of the spec's first case is rebuilt through :mod:`forcedist.studies`
(the spec named in ``meta.json``, :func:`forcedist.studies.cases.plan_cases`,
the case's cached walk) and :func:`forcedist.support_region` is called on a
few of its instants for the pyramid, ``polyhedral-8``, ``polyhedral-8-outer``
and the cone.  The CoM margin over time and the area the pyramid loses against
the cone on every stance come from the ``region`` column set when the table
has it (``region_area_m2``, ``com_margin_m`` ..., filled for the first case),
otherwise from regions computed here for every stance under the pyramid and
the cone.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from forcedist.reports.data import REGION_COLUMNS, Progress, ReportData, _quiet

log = logging.getLogger(__name__)

#: The friction models drawn at the chosen instants.
DRAWN = ("pyramid", "polyhedral-8", "polyhedral-8-outer", "cone")
#: The models of the area table when regions are computed here (no ``region`` columns).
SERIES = ("pyramid", "cone")
#: Instants drawn.
INSTANTS = 4


@dataclass
class RegionSection:
    """What the report shows of support regions (``None`` fields: not available)."""

    case: str
    robot: str
    source: str
    instants: list[tuple[str, list[Any]]] = field(default_factory=list)
    series: pd.DataFrame = field(default_factory=pd.DataFrame)
    loss: pd.DataFrame = field(default_factory=pd.DataFrame)
    time_s: float = 0.0
    note: str = ""


def first_entry(data: ReportData) -> tuple[Any, str]:
    """The spec's first case entry (a walk or a folder), or ``None`` and the reason why not.

    The spec is the file ``meta.json`` names when it is there and unchanged
    (same SHA-256), else the shipped spec of that name when its hash matches.
    Only its cases are read (:func:`forcedist.studies.spec.spec_cases`): no robot
    is loaded until the walk is rebuilt.
    """
    from forcedist.studies.spec import SpecError, spec_cases

    found = data.meta.get("spec")
    spec_meta: dict[str, Any] = found if isinstance(found, dict) else {}
    digest = spec_meta.get("sha256")
    tried = []
    for where in (spec_meta.get("source"), spec_meta.get("name")):
        if not where:
            continue
        if where == spec_meta.get("source") and not Path(str(where)).is_file():
            tried.append(f"{where}: no such file")
            continue
        try:
            cases, found_digest = spec_cases(str(where))
        except SpecError as exn:
            tried.append(str(exn))
            continue
        if digest and found_digest != digest:
            tried.append(f"{where}: changed since the study ran (SHA-256 differs)")
            continue
        return cases[0], ""
    return None, ("the study's spec could not be read again, so its walk cannot be rebuilt"
                  + (f" ({'; '.join(tried)})" if tried else " (meta.json names none)"))


def plan_first(entry: Any) -> Any:
    """The :class:`forcedist.studies.cases.CaseSource` of a spec's first case entry."""
    from forcedist.studies.cases import folder_case, walk_cases
    from forcedist.studies.entries import FolderCase

    return folder_case(entry) if isinstance(entry, FolderCase) else walk_cases(entry)[0]


def _region_rows(data: ReportData, case: str) -> pd.DataFrame:
    """The ``region`` columns of the case's rows, one row per (stance, friction model)."""
    t = data.table
    mine = t.loc[(t["case"] == case).to_numpy(), ["stance_id", "friction"]]
    mine = mine.assign(friction=mine["friction"].astype(str))
    mine = mine[(mine["friction"] != "").to_numpy()].drop_duplicates(["stance_id", "friction"])
    rows = mine.join(data.take(["t", *REGION_COLUMNS], mine))
    rows = rows[(rows["region_status"].astype(str) != "").to_numpy()]
    if rows.empty:
        return rows
    return rows.drop_duplicates(["stance_id", "friction"]).sort_values(
        ["friction", "stance_id"], kind="stable").reset_index(drop=True)


def _computed_rows(stances: Any, case: Any) -> pd.DataFrame:
    """Regions of every stance under :data:`SERIES`, as the ``region`` columns would hold them."""
    from forcedist.regions import region_columns

    out = []
    for friction in SERIES:
        for i, stance in enumerate(stances):
            row = region_columns(stance, friction=friction)
            out.append({"stance_id": i, "t": case.times[i], "friction": friction,
                        **{k: row[k] for k in REGION_COLUMNS}})
    return pd.DataFrame(out)


def area_loss(rows: pd.DataFrame) -> pd.DataFrame:
    """Per friction model: area statistics and the area lost against the cone, per stance."""
    ok = rows[rows["region_status"].astype(str) == "ok"]
    cone = ok[ok["friction"] == "cone"].set_index("stance_id")["region_area_m2"]
    out = []
    for friction, sel in ok.groupby("friction", sort=False):
        area = sel.set_index("stance_id")["region_area_m2"]
        both = area.index.intersection(cone.index)
        loss = (1.0 - area.loc[both] / cone.loc[both]).to_numpy(dtype=float)
        margin = sel["com_margin_m"].to_numpy(dtype=float)
        out.append({"friction": friction, "stances": len(sel),
                    "area_median": float(area.median()), "area_min": float(area.min()),
                    "area_max": float(area.max()),
                    "loss_median": float(np.median(loss)) if loss.size else math.nan,
                    "loss_min": float(loss.min()) if loss.size else math.nan,
                    "loss_max": float(loss.max()) if loss.size else math.nan,
                    "margin_min": float(np.nanmin(margin)) if np.isfinite(margin).any()
                    else math.nan})
    order = {"pyramid": 0, "cone": 99}
    return pd.DataFrame(out).sort_values(
        "friction", key=lambda s: s.map(lambda f: (order.get(f, 50), f))) if out else (
        pd.DataFrame(out))


def choose_instants(series: pd.DataFrame, n: int, count: int = INSTANTS) -> list[int]:
    """Stance indices to draw: evenly spread over the walk, and the tightest (pyramid margin)."""
    picks = [round(k * (n - 1) / max(1, count - 2)) for k in range(count - 1)]
    pyramid = series[series["friction"] == "pyramid"] if len(series) else series
    if len(pyramid) and pyramid["com_margin_m"].notna().any():
        at = int(np.nanargmin(pyramid["com_margin_m"].to_numpy(dtype=float)))
        picks.append(int(pyramid["stance_id"].to_numpy()[at]))
    chosen = sorted(set(p for p in picks if 0 <= p < n))
    return chosen[:count]


@dataclass
class RegionInputs:
    """What the region section reads of the table, before the table is let go.

    ``entry``: the spec's first case entry, ``name``: its case's name (``""`` with
    ``note`` saying why there is none).
    """

    entry: Any
    name: str
    rows: pd.DataFrame
    note: str = ""


def region_inputs(data: ReportData) -> RegionInputs:
    """The spec's first case and its ``region`` columns (if the table has them)."""
    from forcedist.studies.cases import first_case_name

    entry, why = first_entry(data)
    if entry is None:
        log.info("no support regions in the report: %s", why)
        return RegionInputs(None, "", pd.DataFrame(), why)
    name = first_case_name(entry)
    if name not in {str(c) for c in data.table["case"].cat.categories}:
        return RegionInputs(None, "", pd.DataFrame(),
                            f"the spec's first case {name} is not in the table")
    rows = _region_rows(data, name) if data.has("region_status") else pd.DataFrame()
    return RegionInputs(entry, name, rows)


def region_section(inputs: RegionInputs, progress: Progress = _quiet) -> RegionSection:
    """The region section of the report: the first case's walk rebuilt, its regions drawn."""
    start = time.perf_counter()
    if inputs.entry is None:
        return RegionSection("", "", "", note=inputs.note)
    from forcedist.errors import ForcedistError
    from forcedist.regions import clear_cache, support_region

    progress(f"support regions of {inputs.name}: rebuilding its walk...")
    case = plan_first(inputs.entry)
    stances = case.stances()
    if not stances or stances[0].body is None:
        return RegionSection(case.name, case.robot, "",
                             note="the case's stances have no body block (no CoM to move)")
    rows, source = inputs.rows, "columns"
    if rows.empty:
        source = "computed"
        progress(f"support regions: {len(stances)} stances x {len(SERIES)} models (no "
                 "region columns in the table)...")
        rows = _computed_rows(stances, case)
    picks = choose_instants(rows, len(stances))
    drawn = []
    try:
        for i in picks:
            regions = [support_region(stances[i], friction=f) for f in DRAWN]
            title = (f"t = {case.times[i]:.2f} s, {case.events[i]}"
                     f"{' ' + case.event_legs[i] if case.event_legs[i] else ''}")
            drawn.append((title, regions))
    except ForcedistError as exn:
        return RegionSection(case.name, case.robot, source,
                             note=f"support regions could not be computed: {exn}")
    clear_cache()  # the regions' built problems: not needed once drawn
    series = rows[["stance_id", "t", "friction", "com_margin_m"]].copy()
    return RegionSection(case.name, case.robot, source, drawn, series, area_loss(rows),
                         time.perf_counter() - start)
