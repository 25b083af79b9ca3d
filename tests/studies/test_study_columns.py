"""Extra column sets: named by the spec, computed per batch, empty on failed rows."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from studies.study_helpers import write_spec

import forcedist
from forcedist.studies import SpecError, load_spec, run_study
from forcedist.studies.results import schema

BODY = """
[[formulations]]
method = "equilibrating"

[[formulations]]
method = "study-fake-raise"
"""


def test_a_column_set_adds_its_columns_to_every_row(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, BODY, header='columns = ["study-fake-columns"]')
    run = run_study(spec, tmp_path / "out", workers=0, progress=False)
    table = run.table
    legs = ["L1", "R1", "L2", "L3", "R3"]
    assert list(table.columns) == list(schema(legs, {
        "fake.loaded": "int64", "fake.heaviest": "str", "fake.top_fz": "float64"}))
    eq = table[table.method == "equilibrating"]
    for _, row in eq.iterrows():
        stance = forcedist.Stance.from_json(spec.parent / "stances"
                                            / f"stance-{row.stance_id}.json")
        forces = forcedist.solve(stance, "equilibrating").forces
        fn = np.einsum("ij,ij->i", forces, stance.normals)
        assert row["fake.loaded"] == int((fn > 0).sum())
        assert row["fake.heaviest"] == stance.names[int(np.argmax(forces[:, 2]))]
        np.testing.assert_allclose(row["fake.top_fz"], forces[:, 2].max(), rtol=1e-12)
    failed = table[table.method == "study-fake-raise"]
    assert len(failed) == 4 and (failed.status == "error").all()
    assert (failed["fake.loaded"] == -1).all() and (failed["fake.heaviest"] == "").all()
    assert failed["fake.top_fz"].isna().all()


def test_an_unknown_column_set_is_refused(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, BODY, header='columns = ["regions"]')
    with pytest.raises(SpecError, match="unknown column set 'regions'; column sets: "
                                        "study-fake-columns"):
        load_spec(spec)
