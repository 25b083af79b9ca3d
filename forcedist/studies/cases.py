"""Cases: what a study solves, planned cheaply in the main process, built where they are solved.

A *case* is one robot walking one seeded terrain with one gait (named
``robot/terrain-seed/gait``), or one folder of stance files (``stances/NAME``).
Its samples are the instants the spec asks for (by default the paper's: just
before and after each lift-off and touch-down), numbered ``stance_id`` 0, 1, ...
in time order.

:func:`plan_cases` lists the cases of a spec as :class:`CaseSource` objects
without building a walk: a walk's instants and supports follow from its gait
(:func:`forcedist.robots.walk_instants`), so the main process knows every row
of the study while holding no stance.  A worker builds the stances of a walk
case itself (:meth:`CaseSource.stances`, cached for the last few cases of the
process); a folder case carries the stances it read.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from forcedist.model.stance import Stance
from forcedist.studies.entries import FolderCase, SpecError, StudySpec, WalkCase

#: The index file ``forcedist walk --out`` writes next to the stance files.
INDEX_FILE = "index.json"
#: Walk cases a process keeps built (a worker takes chunks of one case in a row).
CACHED_CASES = 4


@dataclass(frozen=True, eq=False)
class CaseSource:
    """One case as planned: its key columns, its instants, and how to build its stances.

    Attributes
    ----------
    legs
        The robot's contact names in order (a folder case: every name its stances use).
    times, events, event_legs, n_support
        Per sample (``stance_id`` order): instant (s), event, the event's leg(s)
        (``""`` on the grid), number of contacts in support.
    walk
        The spec entry a walk case comes from (its stances are built from it).
    folder
        A folder case's stances (read when the case was planned).
    columns
        The case's own extra column sets (beside the spec's).
    """

    name: str
    robot: str
    terrain: str
    seed: int
    gait: str
    legs: tuple[str, ...]
    times: tuple[float, ...]
    events: tuple[str, ...]
    event_legs: tuple[str, ...]
    n_support: tuple[int, ...]
    walk: WalkCase | None = None
    folder: tuple[Stance, ...] = ()
    columns: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        """Number of samples (stances)."""
        return len(self.times)

    def stances(self) -> tuple[Stance, ...]:
        """The case's stances, in ``stance_id`` order (a walk's are built, then cached)."""
        if self.walk is None:
            return self.folder
        key = (self.name, repr(self.walk))  # terrain parameters may hold lists
        if key in _BUILT:
            _BUILT.move_to_end(key)
            return _BUILT[key]
        stances = _build_walk(self)
        _BUILT[key] = stances
        while len(_BUILT) > CACHED_CASES:
            _BUILT.popitem(last=False)
        return stances


_BUILT: OrderedDict[tuple[str, str], tuple[Stance, ...]] = OrderedDict()


def plan_cases(spec: StudySpec) -> list[CaseSource]:
    """Every case of the spec, in spec order, without building any walk."""
    cases: list[CaseSource] = []
    for entry in spec.cases:
        cases.extend([folder_case(entry)] if isinstance(entry, FolderCase)
                     else walk_cases(entry))
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise SpecError(f"spec {spec.name}: case names repeat: {', '.join(sorted(names))}")
    return cases


def walk_case_name(robot: str, terrain: str, seed: int, gait: str) -> str:
    """The name of a walk case: ``robot/terrain-seed/gait``."""
    return f"{robot}/{terrain}-{seed}/{gait}"


def first_case_name(entry: WalkCase | FolderCase) -> str:
    """The name of the first case a spec entry plans (no robot loaded, no folder read)."""
    if isinstance(entry, FolderCase):
        return f"stances/{entry.name}"
    return walk_case_name(entry.robot, entry.terrain, entry.seeds[0], entry.gaits[0])


def walk_cases(entry: WalkCase) -> list[CaseSource]:
    """The cases of a robot's walks: one per (seed, gait), from the gait's instants."""
    from forcedist.robots import load, walk_instants

    robot = load(entry.robot)
    contacts = {leg.name: len(leg.contacts) for leg in robot.legs}
    out = []
    for gait in entry.gaits:
        instants = [i for i in walk_instants(robot, gait=gait, trajectory=entry.trajectory,
                                             duration=entry.duration, grid_dt=entry.grid_dt)
                    if i.event in entry.events]
        counts = tuple(sum(contacts[leg] for leg in i.support) for i in instants)
        if any(n < 2 for n in counts):
            raise SpecError(f"case {entry.robot} {gait}: an instant has fewer than two "
                            "contacts in support (raise the duty factor)")
        for seed in entry.seeds:
            out.append(CaseSource(
                name=walk_case_name(entry.robot, entry.terrain, seed, gait), robot=entry.robot,
                terrain=entry.terrain, seed=seed, gait=gait,
                legs=tuple(str(f) for f in robot.feet),
                times=tuple(float(i.time) for i in instants),
                events=tuple(str(i.event) for i in instants),
                event_legs=tuple(str(i.leg or "") for i in instants),
                n_support=counts, walk=entry, columns=entry.columns))
    return out


def _build_walk(case: CaseSource) -> tuple[Stance, ...]:
    """The stances of a walk case, checked against its planned instants."""
    from forcedist.robots import load, make_terrain, walk

    entry = case.walk
    assert entry is not None
    terrain = make_terrain(entry.terrain, seed=case.seed, **dict(entry.terrain_params))
    samples = walk(load(entry.robot), terrain, gait=case.gait, trajectory=entry.trajectory,
                   duration=entry.duration, mu=entry.mu, grid_dt=entry.grid_dt)
    chosen = sorted((s for s in samples if s.event in entry.events), key=lambda s: s.time)
    built = [(float(s.time), str(s.event), s.stance.n) for s in chosen]
    if built != list(zip(case.times, case.events, case.n_support, strict=True)):
        raise RuntimeError(f"case {case.name}: the walk's samples differ from its planned "
                           "instants (forcedist.robots.walk_instants)")
    return tuple(s.stance for s in chosen)


def folder_case(entry: FolderCase) -> CaseSource:
    """A case read from ``entry.path``: every ``*.json`` stance file, in name order.

    When the folder holds an ``index.json`` (a list of objects with ``file``
    and optionally ``time``, ``event`` and ``leg``), the instants come from
    it; otherwise ``t`` is the file's position and ``event`` is ``"file"``.
    """
    index = _read_index(entry.path)
    files = sorted(p for p in entry.path.glob("*.json") if p.name != INDEX_FILE)
    if index is not None:
        files = [entry.path / str(item["file"]) for item in index]
    if not files:
        raise SpecError(f"case {entry.name}: no stance files (*.json) in {entry.path}")
    stances = [Stance.from_json(path) for path in files]
    legs: dict[str, None] = {}
    for stance in stances:
        legs.update(dict.fromkeys(stance.names))
    items: list[dict[str, Any]] = index if index is not None else [{}] * len(files)
    return CaseSource(
        name=first_case_name(entry), robot=entry.robot, terrain="", seed=-1, gait="",
        legs=tuple(legs), times=tuple(float(it.get("time", i)) for i, it in enumerate(items)),
        events=tuple(str(it.get("event", "file")) for it in items),
        event_legs=tuple(str(it.get("leg") or "") for it in items),
        n_support=tuple(s.n for s in stances), folder=tuple(stances), columns=entry.columns)


def _read_index(folder: Path) -> list[dict[str, Any]] | None:
    path = folder / INDEX_FILE
    if not path.is_file():
        return None
    data = json.loads(path.read_text(encoding="utf-8"))
    if isinstance(data, dict):
        data = data.get("stances", data.get("samples"))
    if not isinstance(data, list) or not all(isinstance(d, dict) and "file" in d for d in data):
        raise SpecError(f"{path}: expected a list of objects with a 'file' key")
    return data


def study_legs(cases: list[CaseSource]) -> list[str]:
    """The union of the cases' legs, in first-seen order (the table's per-leg columns)."""
    legs: dict[str, None] = {}
    for case in cases:
        legs.update(dict.fromkeys(case.legs))
    return list(legs)
