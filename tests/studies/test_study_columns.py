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
                                        "region, study-fake-columns"):
        load_spec(spec)


REGION_SPEC = """
name = "regions"
solvers = ["highs", "clarabel"]

[[cases]]
name = "with"
stances = "stances"
columns = ["region"]

[[cases]]
name = "without"
stances = "stances"

[[formulations]]
method = "equilibrating"
friction = ["pyramid", "cone"]

[[formulations]]
method = "min-max-force"
friction = ["pyramid", "cone", "polyhedral-8-outer"]
"""


def _region_stances(folder: Path) -> Path:
    """The shipped ASV stance, the same with its CoM 0.2 m sideways, and one without a body
    (a wrench only: no CoM to move, so no region)."""
    import json

    from studies.study_helpers import ASV_STANCE

    folder.mkdir(parents=True)
    data = json.loads(ASV_STANCE.read_text())
    (folder / "stance-0.json").write_text(json.dumps(data))
    data["body"]["com"][1] += 0.2
    (folder / "stance-1.json").write_text(json.dumps(data))
    wrench = forcedist.Stance.from_json(ASV_STANCE).wrench
    bodiless = forcedist.Stance.from_json(ASV_STANCE).with_wrench(wrench)
    bodiless.to_json(folder / "stance-2.json")
    return folder


def test_a_case_s_region_columns_match_the_region_computed_directly(tmp_path: Path) -> None:
    """The ``region`` set of one case: every row of a (stance, friction) carries the region
    forcedist.support_region computes for them alone (to 1e-9: the projection's solves
    are warm-started, so a region computed after others differs in the 12th digit); a
    stance without a body says why it has none; the other case's rows stay empty."""
    _region_stances(tmp_path / "stances")
    spec = tmp_path / "regions.toml"
    spec.write_text(REGION_SPEC, encoding="utf-8")
    assert load_spec(spec).all_columns == ("region",)
    table = run_study(spec, tmp_path / "out", workers=0, progress=False).table
    assert {"region_area_m2", "com_margin_m", "region_status"} <= set(table.columns)
    without = table[table.case == "stances/without"]
    assert without.region_area_m2.isna().all() and (without.region_status == "").all()
    assert (without.region_solves == -1).all() and not without.region_converged.any()
    with_ = table[table.case == "stances/with"]
    # equilibrating x 2 models; min-max-force: pyramid and octagon (highs, clarabel), cone
    assert len(with_) == 3 * (2 + 2 + 2 + 1) and (with_.status == "optimal").all()
    bodiless = with_[with_.stance_id == 2]
    assert (bodiless.region_status == "NoBodyError").all()
    assert bodiless.com_margin_m.isna().all()
    for (stance_id, friction), rows in with_[with_.stance_id < 2].groupby(
            ["stance_id", "friction"]):
        stance = forcedist.Stance.from_json(tmp_path / "stances" / f"stance-{stance_id}.json")
        region = forcedist.support_region(stance, friction=friction)
        assert region.area > 0 and (rows.region_status == region.status).all()
        np.testing.assert_allclose(rows.region_area_m2, region.area, rtol=1e-9)
        np.testing.assert_allclose(rows.region_outer_area_m2, region.outer_area, rtol=1e-9)
        np.testing.assert_allclose(rows.com_margin_m, region.com_margin, rtol=1e-9,
                                   atol=1e-12)
        assert (rows.region_solves == region.solves).all()
    # the same region whatever the CoM: the CoM moved 0.2 m sideways, its margin moves
    ok = with_[with_.stance_id < 2]
    area = ok.groupby(["friction", "stance_id"]).region_area_m2.first().unstack()
    np.testing.assert_allclose(area[0], area[1], rtol=1e-3)
    # the region grows from the pyramid to the cone to the circumscribed octagon
    median = ok.groupby("friction").region_area_m2.median()
    assert median["pyramid"] < median["cone"] < median["polyhedral-8-outer"]
