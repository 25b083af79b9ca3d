"""A spec's option values, settings, name and list fields are refused before anything runs."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import pytest
from studies.study_helpers import write_spec, write_stances

from forcedist.cli import main
from forcedist.errors import InputError
from forcedist.studies import SpecError, load_spec, run_study
from forcedist.studies.runner import check_options
from forcedist.studies.spec import parse_spec
from forcedist.studies.variants import expand


def _spec(tmp_path: Path, formulations: str, top: str = "") -> dict[str, Any]:
    """A parsed spec's data over a folder of one stance (nothing is solved to parse it)."""
    import tomllib

    write_stances(tmp_path / "stances", 1)
    return tomllib.loads(f'name = "values"\nsolvers = ["clarabel"]\n{top}\n[[cases]]\n'
                         f'name = "one"\nstances = "{tmp_path / "stances"}"\n{formulations}')


@pytest.mark.parametrize("formulation, needle", [
    ('method = "min-max-force"\noptions = { tie_break = "yes" }',
     "tie_break must be true or false, got 'yes'"),
    ('method = "feasibility"\noptions = { margin = 1 }', "margin must be true or false"),
    ('method = "min-max-force"\noptions = { norm = "3" }', "norm must be inf, 1 or 2"),
    ('method = "min-friction-angle"\noptions = { tol = 5 }', "tol must lie in [1e-10, 0.1]"),
    ('method = "pseudo-inverse-reference"',
     "method 'pseudo-inverse-reference' needs the option reference"),
    ('method = "variable-compliance"\noptions = { floor = 2 }', "floor must lie in (0, 1]"),
    ('method = "variable-compliance"\noptions = { floor = "low" }', "floor must be a number"),
])
def test_a_bad_option_value_is_refused_by_the_methods_own_rule(tmp_path: Path, formulation: str,
                                                                needle: str) -> None:
    with pytest.raises(SpecError) as info:
        parse_spec(_spec(tmp_path, f"[[formulations]]\n{formulation}\n"))
    assert "formulations[0]" in str(info.value) and needle in str(info.value)


def test_good_option_values_and_stance_dependent_ones_pass(tmp_path: Path) -> None:
    """A value whose check needs the stance (a reference's shape) is left to the rows."""
    spec = parse_spec(_spec(tmp_path, '[[formulations]]\nmethod = "min-max-force"\n'
                                      'options = { tie_break = false }\n'
                                      '[[formulations]]\nmethod = "pseudo-inverse-reference"\n'
                                      'options = { reference = [[0.0, 0.0, 1.0]] }\n'
                                      '[[formulations]]\nmethod = "variable-compliance"\n'
                                      'options = { floor = 0.1 }\n',
                            top='settings = ["default", "high_accuracy"]'))
    assert {v.method for v in expand(spec)} == {"min-max-force", "pseudo-inverse-reference",
                                                "variable-compliance"}


def test_a_list_valued_option_runs(tmp_path: Path) -> None:
    """A reference force set (a TOML array) makes a hashable variant, solved on each row."""
    rows = ", ".join(["[0.0, 0.0, 1.0]"] * 5)  # the ASV stance has five contacts
    spec = write_spec(tmp_path, '[[formulations]]\nmethod = "pseudo-inverse-reference"\n'
                                f"options = {{ reference = [{rows}] }}\n", stances=1)
    run = run_study(spec, tmp_path / "out", workers=0, progress=False, csv=False)
    assert run.rows == 1 and list(run.table.status) == ["optimal"]


def test_an_unknown_settings_profile_is_refused(tmp_path: Path) -> None:
    data = _spec(tmp_path, '[[formulations]]\nmethod = "min-max-force"\n',
                 top='settings = ["nope"]')
    with pytest.raises(SpecError, match="settings: unknown settings profile 'nope'; valid "
                                        "profiles: default, high_accuracy"):
        parse_spec(data)
    data["settings"] = "default"
    with pytest.raises(SpecError, match=r"settings: must be a list of names, got 'default' "
                                        r"\(for one, write \[\"default\"\]\)"):
        parse_spec(data)


def test_a_friction_name_alone_is_refused_as_every_list_of_names(tmp_path: Path) -> None:
    data = _spec(tmp_path, '[[formulations]]\nmethod = "min-max-force"\nfriction = "cone"\n')
    with pytest.raises(SpecError, match=r"friction: must be a list of names, got 'cone' "
                                        r"\(for one, write \[\"cone\"\]\)"):
        parse_spec(data)
    data["formulations"][0]["friction"] = ["cone"]
    assert parse_spec(data).formulations[0].frictions == ("cone",)


@pytest.mark.parametrize("name", ["../../escaped", "", ".", "..", ".hidden", "a/b", "a\\b",
                                  " padded", "tab\there", 5])
def test_a_name_that_is_not_a_plain_folder_name_is_refused(tmp_path: Path, name: Any) -> None:
    data = _spec(tmp_path, '[[formulations]]\nmethod = "pseudo-inverse"\n')
    data["name"] = name
    with pytest.raises(SpecError, match="name: must be a"):
        parse_spec(data)


def test_plain_names_are_taken(tmp_path: Path) -> None:
    data = _spec(tmp_path, '[[formulations]]\nmethod = "pseudo-inverse"\n')
    for name in ("my study", "kw-1990", "études_2"):
        data["name"] = name
        assert parse_spec(data).name == name


def test_a_bad_spec_runs_nothing_and_exits_2(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    planned: list[Any] = []
    monkeypatch.setattr("forcedist.studies.runner.plan_cases", planned.append)
    for body, needle in [
        ('[[formulations]]\nmethod = "min-max-force"\noptions = { tie_break = "yes" }\n',
         "tie_break must be true or false"),
        ('[[formulations]]\nmethod = "pseudo-inverse-reference"\n', "needs the option reference"),
    ]:
        spec = write_spec(tmp_path, body, stances=1)
        out = tmp_path / "out"
        assert main(["study", str(spec), "--out", str(out), "--workers", "0"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("forcedist: error: spec small: formulations[0]") and needle in err
        assert "Traceback" not in err and not out.exists()
    spec = write_spec(tmp_path, '[[formulations]]\nmethod = "equilibrating"\n', stances=1,
                      header='settings = ["nope"]')
    assert main(["study", str(spec), "--out", str(tmp_path / "out"), "--workers", "0"]) == 2
    assert "unknown settings profile 'nope'" in capsys.readouterr().err
    assert planned == []


def test_a_bad_name_writes_nothing_outside_reports(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    spec = write_spec(tmp_path, '[[formulations]]\nmethod = "pseudo-inverse"\n', stances=1)
    spec.write_text(spec.read_text().replace('name = "small"', 'name = "../../escaped"'))
    with pytest.raises(SpecError, match="name: must be a plain folder name"):
        run_study(spec, workers=0, progress=False)
    # a StudySpec made in code is checked too, when its name makes the output folder
    good = load_spec(write_spec(tmp_path, '[[formulations]]\nmethod = "pseudo-inverse"\n',
                                stances=1))
    for name in ("../../escaped", ""):
        with pytest.raises(SpecError, match="name: must be a plain folder name"):
            run_study(dataclasses.replace(good, name=name), workers=0, progress=False)
    assert list(work.iterdir()) == [] and not (tmp_path / "escaped").exists()


def test_an_empty_out_is_refused_before_the_spec_is_read(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="--out is empty; give an output folder"):
        check_options(out="")
    start = time.monotonic()
    assert main(["study", "kumar-waldron-1990", "--out", ""]) == 2
    err = capsys.readouterr().err
    assert err == "forcedist: error: --out is empty; give an output folder (created if missing)\n"
    assert time.monotonic() - start < 5 and list(tmp_path.iterdir()) == []
    with pytest.raises(InputError, match="--out is empty"):
        run_study("kumar-waldron-1990", "", progress=False)
