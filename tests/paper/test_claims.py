"""The claims of Kumar & Waldron (1990), Fig. 4, on the shipped study spec (issue 7).

The shipped ``kumar-waldron-1990`` spec is run on reduced seeds: its rough-terrain
ASV walk on terrain seeds 0-2, the paper's methods (a)-(f) under the pyramid, with
the reference LP route (HiGHS), and its flat-ground walk.  Each claim's measure and
band live in one table, :data:`forcedist.reports.paper.CLAIMS`, with the reason for
its width; this file
asserts them one by one.  Timing claims (Table 2) are measured by ``forcedist bench``
and the study and shown in the report, never asserted here.
"""

from __future__ import annotations

import dataclasses
import html
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from forcedist.reports.paper import (
    CLAIMS,
    PAPER_METHODS,
    REFERENCE_SOLVERS,
    Claim,
    evaluate_claims,
)
from forcedist.reports.report import render
from forcedist.studies.runner import run_study
from forcedist.studies.spec import WalkCase, load_spec

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    spec = load_spec("kumar-waldron-1990")
    methods = {m for m, _ in PAPER_METHODS.values()}
    forms = tuple(
        dataclasses.replace(f, frictions=("pyramid",), solvers=None,
                            norms=tuple(n for n in f.norms if n == "inf"))
        for f in spec.formulations if f.method in methods
    )
    rough = next(c for c in spec.cases if isinstance(c, WalkCase) and c.terrain == "rough")
    flat = next(c for c in spec.cases if isinstance(c, WalkCase) and c.terrain == "flat")
    cases = (dataclasses.replace(rough, seeds=SEEDS), flat)
    reduced = dataclasses.replace(spec, name="paper-claims", cases=cases, formulations=forms,
                                  solvers=(REFERENCE_SOLVERS[0],))
    out: Path = tmp_path_factory.mktemp("paper")
    run_study(reduced, out=out, workers=0, progress=False)
    return out


@pytest.fixture(scope="module")
def table(results: Path) -> pd.DataFrame:
    return pd.read_parquet(results / "results.parquet")


@pytest.fixture(scope="module")
def claims(table: pd.DataFrame) -> dict[str, dict]:
    return {c["id"]: c for c in evaluate_claims(table)["claims"]}


def test_the_reduced_study_covers_every_method_and_seed(table: pd.DataFrame) -> None:
    assert sorted(table[table["terrain"] == "rough"]["seed"].unique()) == list(SEEDS)
    assert set(table["terrain"]) == {"rough", "flat"}
    assert set(table["method"]) == {m for m, _ in PAPER_METHODS.values()}
    assert (table["status"] == "optimal").all()
    assert set(table["n_support"]) == {4, 5}  # the paper's 4 to 5 legs in support


@pytest.mark.parametrize("claim", [c for c in CLAIMS if c.band is not None], ids=lambda c: c.id)
def test_claim(claim: Claim, claims: dict[str, dict]) -> None:
    entry = claims[claim.id]
    assert len(entry["values"]) == (1 if claim.even else len(SEEDS))
    assert entry["holds"], (
        f"{entry['claim']}: ours {entry['forcedist']} per seed {entry['values']}; "
        f"band: {entry['note']}"
    )


def test_f_differs_from_a_on_uneven_terrain(table: pd.DataFrame) -> None:
    rough = table[table["terrain"] == "rough"]
    a = rough[rough["method"] == "equilibrating"].sort_values(["seed", "stance_id"])
    f = rough[rough["method"] == "variable-compliance"].sort_values(["seed", "stance_id"])
    fn = [c for c in table.columns if c.startswith("fn.")]
    diff = np.nanmax(np.abs(f[fn].to_numpy() - a[fn].to_numpy()), axis=1)
    assert np.median(diff / a["load"].to_numpy()) > 0.01


def test_the_report_shows_every_claim_beside_the_papers(results: Path) -> None:
    page = render(results).read_text()
    section = page[page.index('id="paper-claims"'):]
    rows = re.findall(r"<tr>(.*?)</tr>", section, re.S)
    claims = [c for c in CLAIMS if c.band is not None]
    assert len(rows) >= len(CLAIMS)
    for claim in claims:
        row = next(r for r in rows if html.escape(claim.text[:30], quote=True) in r)
        assert "does not hold" not in row and "holds" in row
    assert "Table 2: average time of (c) over that of (a)" in section
