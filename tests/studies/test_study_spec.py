"""Specs are validated before anything runs; a bad name is refused with the valid ones."""

from __future__ import annotations

from pathlib import Path

import pytest
from studies.study_helpers import SMALL_FORMULATIONS, write_spec

from forcedist.cli import main
from forcedist.errors import InputError
from forcedist.studies import SpecError, load_spec, run_study, spec_names
from forcedist.studies.variants import expand


def _refused(tmp_path: Path, spec: Path, *needles: str, **kwargs: object) -> None:
    out = tmp_path / "out"
    with pytest.raises(InputError) as info:
        run_study(spec, out, progress=False, **kwargs)  # type: ignore[arg-type]
    for needle in needles:
        assert needle in str(info.value)
    assert not out.exists(), "nothing may run (or be written) for a refused spec"


def test_unknown_key_is_refused(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, SMALL_FORMULATIONS + 'colour = "blue"\n')
    _refused(tmp_path, spec, "formulations[3]", "unknown key(s) colour", "valid keys:")
    top = write_spec(tmp_path, header="repeets = 3")
    _refused(tmp_path, top, "unknown key(s) repeets", "repeats")


def test_misspelt_method_is_refused_with_the_valid_names(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, SMALL_FORMULATIONS.replace("min-max-force", "min-max-forse"))
    _refused(tmp_path, spec, "unknown method 'min-max-forse'", "min-max-force",
             "equilibrating")


def test_unknown_robot_solver_friction_norm_are_refused(tmp_path: Path) -> None:
    robot = tmp_path / "robot.toml"
    robot.write_text('[[cases]]\nrobot = "no-such-robot"\nterrain = "flat"\n'
                     '[[formulations]]\nmethod = "equilibrating"\n')
    _refused(tmp_path, robot, "unknown robot 'no-such-robot'", "asv")
    terrain = tmp_path / "terrain.toml"
    terrain.write_text('[[cases]]\nrobot = "asv"\nterrain = "lava"\n'
                       '[[formulations]]\nmethod = "equilibrating"\n')
    _refused(tmp_path, terrain, "unknown terrain 'lava'", "rough")
    gait = tmp_path / "gait.toml"
    gait.write_text('[[cases]]\nrobot = "asv"\nterrain = "flat"\ngaits = ["moonwalk"]\n'
                    '[[formulations]]\nmethod = "equilibrating"\n')
    _refused(tmp_path, gait, "moonwalk")
    solver = write_spec(tmp_path, SMALL_FORMULATIONS).read_text().replace('"highs"', '"higs"')
    (tmp_path / "solver.toml").write_text(solver)
    _refused(tmp_path, tmp_path / "solver.toml", "unknown solver 'higs'", "clarabel")
    friction = write_spec(tmp_path, '[[formulations]]\nmethod = "equilibrating"\n'
                                    'friction = ["pyramidal"]\n')
    _refused(tmp_path, friction, "pyramidal", "cone")
    norm = write_spec(tmp_path, '[[formulations]]\nmethod = "equilibrating"\nnorms = ["3"]\n')
    _refused(tmp_path, norm, "unknown norm '3'", "inf")


def test_filters_are_checked_up_front(tmp_path: Path) -> None:
    spec = write_spec(tmp_path)
    _refused(tmp_path, spec, "'max-margin'", "min-max-force, study-fake-lp",
             only_methods=["max-margin"])
    _refused(tmp_path, spec, "'osqp'", "clarabel, highs", only_solvers=["osqp"])


def test_cli_reports_a_bad_spec_in_one_line(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["study", str(tmp_path / "missing.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("forcedist: error: no spec file") and "kumar-waldron-1990" in err


def test_spec_values_are_typed(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, header="repeats = 0")
    with pytest.raises(SpecError, match="repeats: must be at least 1"):
        load_spec(spec)


def test_shipped_specs_validate() -> None:
    assert "kumar-waldron-1990" in spec_names()
    spec = load_spec("kumar-waldron-1990")
    variants = expand(spec)
    methods = {v.method for v in variants}
    paper = {"equilibrating", "interaction-lp", "min-max-force", "max-margin", "feasibility",
             "variable-compliance"}
    table1 = {"min-sum-force", "min-friction-angle", "min-norm-friction"}
    assert paper | table1 <= methods
    for method in methods - {"equilibrating", "variable-compliance", "pseudo-inverse"}:
        frictions = {v.friction for v in variants if v.method == method}
        assert frictions == {"pyramid", "cone"}, method
        assert len({v.solver for v in variants if v.method == method}) >= 2, method


def test_seeds_may_be_a_range(tmp_path: Path) -> None:
    body = ('[[cases]]\nrobot = "asv"\nterrain = "rough"\nseeds = {{ {} }}\n'
            '[[formulations]]\nmethod = "equilibrating"\n')
    spec = tmp_path / "range.toml"
    spec.write_text(body.format("start = 3, stop = 7"))
    assert load_spec(spec).cases[0].seeds == (3, 4, 5, 6)  # type: ignore[union-attr]
    spec.write_text(body.format("start = 3, stop = 3"))
    with pytest.raises(SpecError, match="stop: must be at least 4"):
        load_spec(spec)
    spec.write_text(body.format("first = 3"))
    with pytest.raises(SpecError, match="unknown key"):
        load_spec(spec)
    assert len(load_spec("scale").cases[0].seeds) == 250  # type: ignore[union-attr]
