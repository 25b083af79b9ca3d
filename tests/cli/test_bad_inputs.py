"""Every command against a corpus of bad inputs and flags: a one-line error, never a traceback.

Each case is a command line, the exit status it must give (``forcedist --help``
documents them: 2 for bad input, 0 for a definite answer) and a fragment the one
line on stderr must contain: the field, flag or limit at fault, as a user would
need to see it to fix the input.  The stance files live in ``corpus/`` (a few
large ones are written by a fixture).  Commands run in-process through
``forcedist.cli.main`` (fast), a handful as real processes to show that nothing
reaches the terminal past the command (no traceback, no Python warning, nothing
printed by C++ libraries).
"""

from __future__ import annotations

import json
import logging
import math
import subprocess
import sys
from pathlib import Path

import pytest

from forcedist import cli
from forcedist.cli import main
from forcedist.model.limits import MAX_CONTACTS, MAX_FILE_BYTES

CORPUS = Path(__file__).parent / "corpus"
GOOD = str(CORPUS / "good.json")


def _solve(name: str, *more: str) -> list[str]:
    return ["solve", f"{{corpus}}/{name}", "-m", "min-max-force", *more]


#: (stance file in corpus/ or {big}/, fragment of the message): solved with min-max-force.
BAD_STANCE_FILES = [
    # encodings and bytes
    ("utf16-bom.json", "UTF-16 byte-order mark"),
    ("utf16le-no-bom.json", "NUL bytes"),
    ("utf8-bom.json", "UTF-8 byte-order mark"),
    ("utf32.json", "NUL bytes"),
    ("binary.bin", "NUL bytes"),
    ("latin1.json", "is not UTF-8"),
    ("empty.json", "is empty"),
    ("whitespace.json", "is empty"),
    ("nul-byte.json", "NUL bytes"),
    ("gzip.json.gz", "UTF-8"),
    # not JSON, or not RFC 8259
    ("nan.json", "NaN is not a JSON number"),
    ("infinity.json", "Infinity is not a JSON number"),
    ("minus-infinity.json", "-Infinity is not a JSON number"),
    ("overflow-float.json", "1e400 is out of range"),
    ("huge-int.json", "(401 digits) is out of range"),
    ("huge-int-5000-digits.json", "(5001 digits) is out of range"),
    ("duplicate-key.json", "key 'mu' is given twice"),
    ("duplicate-key-contact.json", "key 'name' is given twice"),
    ("trailing-garbage.json", "malformed JSON"),
    ("trailing-comma.json", "malformed JSON"),
    ("single-quotes.json", "malformed JSON"),
    ("comment.json", "malformed JSON"),
    ("truncated.json", "malformed JSON"),
    ("top-list.json", "must be a JSON object"),
    ("top-string.json", "must be a JSON object"),
    ("top-number.json", "must be a JSON object"),
    ("top-null.json", "must be a JSON object"),
    # strings, booleans and null where numbers belong
    ("mu-string.json", "mu must be a JSON number"),
    ("mu-true.json", "mu must be a JSON number"),
    ("mu-false.json", "mu must be a JSON number"),
    ("mu-list.json", "mu must be a JSON number"),
    ("contact-mu-string.json", "contact 0: mu must be a JSON number"),
    ("contact-mu-true.json", "contact 0: mu must be a JSON number"),
    ("position-bool.json", "contact 0: position must be numbers"),
    ("position-string.json", "contact 0: position must be numbers"),
    ("position-null.json", "contact 0: position must be numbers"),
    ("position-object.json", "contact 0: position must be a list of numbers"),
    ("position-nested.json", "contact 0: position must have shape (3,)"),
    ("position-short.json", "contact 0: position must have shape (3,)"),
    ("normal-bool.json", "contact 0: normal must be numbers"),
    ("normal-string.json", "contact 0: normal must be a list of numbers"),
    ("wrench-bool.json", "wrench must be numbers"),
    ("wrench-string.json", "wrench must be a list of numbers"),
    ("wrench-short.json", "wrench must have shape (6,)"),
    ("max-normal-force-string.json", "max_normal_force must be a JSON number"),
    ("max-normal-force-true.json", "max_normal_force must be a JSON number"),
    ("body-mass-string.json", "body.mass must be a JSON number"),
    ("body-mass-true.json", "body.mass must be a JSON number"),
    ("body-mass-null.json", "body.mass must be a JSON number"),
    ("body-gravity-string.json", "body.gravity must be a JSON number"),
    ("body-gravity-list.json", "body.gravity must be a JSON number"),
    ("body-com-bool.json", "body.com must be numbers"),
    ("lc-bool.json", "linear_constraints.A must be numbers"),
    ("lc-string.json", "linear_constraints.A must be numbers"),
    ("lc-b-bool.json", "linear_constraints.b must be numbers"),
    ("lc-ragged.json", "linear_constraints.A must be numbers of shape (k, 3n)"),
    ("lc-empty.json", "linear_constraints.A must have shape (k, 3n)"),
    ("lc-columns.json", "3n = 9 columns"),
    ("lc-keys.json", "keys A and b"),
    # names
    ("name-number.json", "contact 0: name must be a string"),
    ("name-null.json", "contact 0: name must be a string"),
    ("name-long.json", "contact 0: name must have 1 to 64 characters"),
    ("name-control.json", "contact 0: name must be printable"),
    ("name-newline.json", "contact 0: name must be printable"),
    ("name-surrogate.json", "contact 0: name is not valid Unicode"),
    ("name-empty.json", "contact 0: name must have 1 to 64 characters"),
    ("name-repeated.json", "names must be unique; repeated: A"),
    # beyond the limits (docs/stance-format.md, Limits)
    ("mu-1e300.json", "beyond the limit 100"),
    ("position-1e300.json", "contact 0: position has a value of magnitude 1e+300, beyond the "
                            "limit 1e+06 m"),
    ("position-2e6.json", "beyond the limit 1e+06 m"),
    ("normal-1e300.json", "contact 0: normal has a value of magnitude 1e+300"),
    ("normal-1e-300.json", "contact 0: normal is zero"),
    ("wrench-force-1e300.json", "force part has a value of magnitude 1e+300, beyond the limit "
                                "1e+09 N"),
    ("wrench-moment-1e16.json", "moment part has a value of magnitude 1e+16, beyond the limit "
                                "1e+15 N m"),
    ("max-normal-force-1e300.json", "beyond the limit 1e+09 N"),
    ("lc-1e300.json", "linear_constraints.A has a value of magnitude 1e+300"),
    ("body-mass-1e300.json", "body.mass = 1e+300 is beyond the limit 1e+07 kg"),
    ("body-inertia-1e300.json", "body.inertia has a value of magnitude 1e+300"),
    ("body-load-beyond-limit.json", "wrench (from body): the force part"),
    ("body-quaternion-zero.json", "unit quaternion, its norm is 0"),
    ("body-quaternion-1e300.json", "unit quaternion, its norm is inf"),
    ("pos-1e-300-coincide.json", "coincides with contact"),
    ("{big}/many-contacts.json", f"at most {MAX_CONTACTS} contacts, got 20000"),
    ("{big}/too-large.json", f"beyond the limit {MAX_FILE_BYTES}"),
    ("{big}/deep.json", "nested too deeply"),
    ("{big}/many-rows.json", "5000 rows, beyond the limit 4096"),
    # structure
    ("contacts-object.json", "'contacts' must be a list"),
    ("contacts-one.json", "at least 2 contacts, got 1"),
    ("contact-number.json", "contact 3: must be an object"),
    ("contact-missing-normal.json", "contact 0: missing 'normal'"),
    ("contact-unknown-key.json", "contact 0: unknown key(s): friction"),
    ("unknown-key.json", "unknown key(s): extra"),
    ("no-mu.json", "no mu"),
    ("no-wrench.json", "exactly one of wrench and body"),
    ("body-and-wrench.json", "exactly one of wrench and body"),
    ("body-list.json", "body must be an object"),
    ("body-unknown-key.json", "unknown key(s) in body: colour"),
    ("body-inertia-asymmetric.json", "body.inertia must be symmetric"),
    ("no-such-file.json", "no such file"),
    ("", "not a regular file"),  # the corpus folder itself
]

#: (command line, fragment): flags of every command; {corpus}, {tmp} are filled in.
BAD_FLAGS = [
    # the top level
    ([], "the following arguments are required: COMMAND"),
    (["--frobnicate", "methods"], "unrecognized arguments: --frobnicate"),
    (["fly"], "invalid choice: 'fly'"),
    (["-v"], "the following arguments are required: COMMAND"),
    # solve
    (["solve", GOOD], "required: --method"),
    (["solve"], "required: stance"),
    (["solve", GOOD, "-m", "nope"], "unknown method 'nope'; valid methods:"),
    (["solve", GOOD, "-m", ""], "unknown method ''"),
    (["solve", GOOD, "-m", "min-max-force", "-f", "triangle"], "unknown friction model"),
    (["solve", GOOD, "-m", "min-max-force", "-f", ""], "unknown friction model"),
    (["solve", GOOD, "-m", "min-max-force", "-f", "polyhedral-100000"], "K from 3 to 64"),
    (["solve", GOOD, "-m", "min-max-force", "-f", "polyhedral-65-outer"], "K from 3 to 64"),
    (["solve", GOOD, "-m", "min-max-force", "-f", "polyhedral-2"], "K from 3 to 64"),
    (["solve", GOOD, "-m", "min-max-force", "-f", "polyhedral-" + "9" * 5000], "K from 3 to 64"),
    (["solve", GOOD, "-m", "equilibrating", "-s", "highs"], "closed-form: it takes no solver"),
    (["solve", GOOD, "-m", "pseudo-inverse", "-s", "clarabel"], "takes no solver"),
    (["solve", GOOD, "-m", "variable-compliance", "-s", "nope"], "takes no solver"),
    (["solve", GOOD, "-m", "min-max-force", "-s", "nope"], "unknown solver 'nope'"),
    (["solve", GOOD, "-m", "min-max-force", "-s", ""], "unknown solver ''"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "x=1"], "has no option(s) x"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "norm"], "must be KEY=VALUE"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "=1"], "empty KEY"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "norm=1", "-o", "norm=2"], "given twice"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "norm=3"], "norm must be inf, 1 or 2"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "norm=[1]"], "norm must be"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "tie_break=maybe"], "true or false"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "tie_break=1"], "true or false"),
    (["solve", GOOD, "-m", "min-max-force", "-o", "profile=fast"], "default or high_accuracy"),
    (["solve", GOOD, "-m", "feasibility", "-o", "margin=yes"], "margin must be true or false"),
    (["solve", GOOD, "-m", "min-friction-angle", "-o", "tol=abc"], "tol must be a number"),
    (["solve", GOOD, "-m", "min-friction-angle", "-o", "tol=NaN"], "must be finite"),
    (["solve", GOOD, "-m", "min-friction-angle", "-o", "tol=-1"], "tol must lie in"),
    (["solve", GOOD, "-m", "min-friction-angle", "-o", "tol=1e300"], "tol must lie in"),
    (["solve", GOOD, "-m", "pseudo-inverse-reference"], "needs the option reference"),
    (["solve", GOOD, "-m", "pseudo-inverse-reference", "-o", "reference=abc"],
     "reference must be a JSON array of numbers"),
    (["solve", GOOD, "-m", "pseudo-inverse-reference", "-o", "reference=[[1,2,3]]"],
     "reference must be 3 finite force vectors"),
    (["solve", GOOD, "-m", "pseudo-inverse-reference", "-o",
      "reference=[[1,2,3],[1,2,3],[1,2,true]]"], "reference must be a JSON array of numbers"),
    (["solve", GOOD, "-m", "pseudo-inverse-reference", "-o",
      "reference=[[1,2,3],[1,2,3],[1,2,1e300]]"], "reference: every value must lie in"),
    (["solve", GOOD, "-m", "variable-compliance", "-o", "stiffness=abc"],
     "stiffness must be a JSON array"),
    (["solve", GOOD, "-m", "variable-compliance", "-o", "stiffness=[1,2]"],
     "stiffness must give 3 positive finite values"),
    (["solve", GOOD, "-m", "variable-compliance", "-o", "stiffness=[1e300,1,1]"],
     "stiffness: every value must lie in"),
    (["solve", GOOD, "-m", "variable-compliance", "-o", "stiffness=[0,1,1]"],
     "stiffness: every value must lie in"),
    (["solve", GOOD, "-m", "variable-compliance", "-o", "floor=abc"], "floor must be a number"),
    (["solve", GOOD, "-m", "variable-compliance", "-o", "floor=2"], "floor must lie in"),
    (["solve", "{corpus}/collinear.json", "-m", "equilibrating"], "collinear"),
    (["solve", "{corpus}/zero-force.json", "-m", "equilibrating"], "zero force part"),
    (["solve", '{"contacts": [], "mu": 1}', "-m", "equilibrating"], "at least 2 contacts"),
    # methods, solvers, robots
    (["methods", "--bad"], "unrecognized arguments: --bad"),
    (["methods", "extra"], "unrecognized arguments: extra"),
    (["solvers", "--json", "extra"], "unrecognized arguments: extra"),
    (["robots", "--all"], "unrecognized arguments: --all"),
    # walk
    (["walk"], "required: --out"),
    (["walk", "--out", "{corpus}/a-file"], "exists and is not a folder"),
    (["walk", "--out", "{corpus}/a-file/sub"], "is not a writable folder"),
    (["walk", "--out", ""], "give an output folder"),
    (["walk", "--out", "{tmp}", "--terrain-param", "roughness=1"],
     "terrain 'rough' has no parameter 'roughness'; valid parameters: correlation_length"),
    (["walk", "--out", "{tmp}", "--terrain-param", "rms=abc"], "rms must be a number"),
    (["walk", "--out", "{tmp}", "--terrain-param", "rms=-1"], "rms must lie in [0, 10] m"),
    (["walk", "--out", "{tmp}", "--terrain-param", "rms=1e300"], "rms must lie in"),
    (["walk", "--out", "{tmp}", "--terrain-param", "rms=true"], "rms must be a number"),
    (["walk", "--out", "{tmp}", "--terrain-param", "modes=1.5"], "modes must be an integer"),
    (["walk", "--out", "{tmp}", "--terrain-param", "modes=1000000000"], "modes must lie in"),
    (["walk", "--out", "{tmp}", "--terrain-param", "seed=3"], "no parameter 'seed'"),
    (["walk", "--out", "{tmp}", "--terrain-param", "rms"], "must be KEY=VALUE"),
    (["walk", "--out", "{tmp}", "--terrain-param", "rms=0.1", "--terrain-param", "rms=0.2"],
     "given twice"),
    (["walk", "--out", "{tmp}", "-t", "slope", "--terrain-param", "angle_deg=NaN"],
     "must be finite"),
    (["walk", "--out", "{tmp}", "-t", "slope", "--terrain-param", "angle_deg=85"],
     "angle_deg must lie in"),
    (["walk", "--out", "{tmp}", "-t", "steps", "--terrain-param", "run=0"], "run must lie in"),
    (["walk", "--out", "{tmp}", "-t", "flat", "--terrain-param", "level=1e300"],
     "level must lie in"),
    (["walk", "--out", "{tmp}", "-t", "lunar"], "unknown terrain 'lunar'"),
    (["walk", "--out", "{tmp}", "--duration", "-1"], "argument --duration: must be a number"),
    (["walk", "--out", "{tmp}", "--duration", "nan"], "argument --duration"),
    (["walk", "--out", "{tmp}", "--duration", "inf"], "argument --duration"),
    (["walk", "--out", "{tmp}", "--duration", "1e9"], "argument --duration"),
    (["walk", "--out", "{tmp}", "--mu", "0"], "argument --mu: must be a number in (0, 100]"),
    (["walk", "--out", "{tmp}", "--mu", "nan"], "argument --mu"),
    (["walk", "--out", "{tmp}", "--mu", "1e300"], "argument --mu"),
    (["walk", "--out", "{tmp}", "--period", "0"], "argument --period"),
    (["walk", "--out", "{tmp}", "--period", "nan"], "argument --period"),
    (["walk", "--out", "{tmp}", "--grid-dt", "0"], "argument --grid-dt"),
    (["walk", "--out", "{tmp}", "--grid-dt", "-1"], "argument --grid-dt"),
    (["walk", "--out", "{tmp}", "--duration", "600", "--grid-dt", "0.001"], "at most 10000"),
    (["walk", "--out", "{tmp}", "--duration", "600", "--period", "0.1"], "at most 1000"),
    (["walk", "--out", "{tmp}", "--duty-factor", "2"], "argument --duty-factor"),
    (["walk", "--out", "{tmp}", "--duty-factor", "abc"], "or 'variable'"),
    (["walk", "--out", "{tmp}", "--duty-factor", "0"], "argument --duty-factor"),
    (["walk", "--out", "{tmp}", "--duty-factor", "0.1", "--duration", "0.5"],
     "raise the duty factor"),
    (["walk", "--out", "{tmp}", "--seed", "-1"], "argument --seed: must be an integer"),
    (["walk", "--out", "{tmp}", "--seed", "abc"], "argument --seed"),
    (["walk", "--out", "{tmp}", "--seed", "1" * 40], "argument --seed"),
    (["walk", "--out", "{tmp}", "-r", "nope"], "unknown robot 'nope'"),
    (["walk", "--out", "{tmp}", "-r", "{corpus}/not-xml.urdf"], "not XML"),
    (["walk", "--out", "{tmp}", "-r", "{corpus}/not-a-robot.urdf"], "not <robot>"),
    (["walk", "--out", "{tmp}", "-r", "{corpus}/bad-joint.urdf"], "unnamed joint"),
    (["walk", "--out", "{tmp}", "-r", "{corpus}/no-legs.urdf"], "leg tip frame"),
    (["walk", "--out", "{tmp}", "-r", "{corpus}/good.json"], "cannot read URDF"),
    (["walk", "--out", "{tmp}", "-g", "hop"], "unknown gait 'hop'"),
    (["walk", "--out", "{tmp}", "-g", "trot"], "trot needs two left and two right legs"),
    (["walk", "--out", "{tmp}", "--trajectory", "zigzag"], "valid trajectories"),
    # bench: flags only (checked before it starts)
    (["bench", "--stances", "0"], "argument --stances: must be an integer in [2, 10000]"),
    (["bench", "--stances", "-1"], "argument --stances"),
    (["bench", "--stances", "1e9"], "argument --stances"),
    (["bench", "--rounds", "0"], "argument --rounds: must be an integer in [1, 100]"),
    (["bench", "--rounds", "x"], "argument --rounds"),
    (["bench", "--method", "nope"], "unknown method 'nope'"),
    (["bench", "--method", "equilibrating"], "'equilibrating' is closed-form"),
    (["bench", "--solver", "nope"], "unrecognized arguments: --solver"),
    (["bench", "--friction", "bad"], "unknown friction model 'bad'"),
    (["bench", "--friction", "polyhedral-1000"], "K from 3 to 64"),
    (["bench", "--json", "/no/such/folder/x.json"], "argument --json: the folder of"),
    (["bench", "--json", "{corpus}"], "is a folder"),
    # study and report: what the top level guarantees (their own checks are issue 14's)
    (["study"], "required: spec"),
    (["study", "{corpus}/missing.toml"], "no spec file"),
    (["report"], "required: results"),
    (["report", "{tmp}/nothing-here"], "no results.parquet"),
]

#: Inputs at the edge of the limits and other definite answers: exit status 0.
DEFINITE = [
    _solve("good.json"),
    _solve("body-good.json"),
    _solve("big-load.json"),
    _solve("far-from-origin.json"),
    _solve("infeasible.json"),
    _solve("tiny-mu.json"),
    ["solve", "{corpus}/unbounded-max-margin.json", "-m", "max-margin"],
    _solve("infeasible.json", "-s", "all"),
    _solve("good.json", "-f", "polyhedral-64", "--json"),
    ["solve", GOOD, "-m", "equilibrating", "-s", "all"],
    ["solve", "{big}/max-contacts.json", "-m", "min-max-force"],
    ["solve", "{big}/max-contacts.json", "-m", "interaction-lp"],
    ["solve", "{big}/max-rows.json", "-m", "min-sum-force", "--json"],
    ["methods", "--options"],
    ["solvers", "--json"],
]


@pytest.fixture(scope="module")
def big(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Stance files too large to keep in the corpus: written once per test module."""
    folder = tmp_path_factory.mktemp("big")
    good = json.loads((CORPUS / "good.json").read_text())
    many = dict(good, contacts=[{"name": f"c{i}", "position": [i * 0.01, i % 7, 0],
                                 "normal": [0, 0, 1]} for i in range(20000)])
    (folder / "many-contacts.json").write_text(json.dumps(many))
    with (folder / "too-large.json").open("w") as f:
        f.write('{"contacts": [], "pad": "')
        f.write("x" * (MAX_FILE_BYTES + 1))
        f.write('"}')
    (folder / "deep.json").write_text('{"contacts": ' + "[" * 100_000 + "]" * 100_000 + "}")
    rows = dict(good, linear_constraints={"A": [[0] * 9] * 5000, "b": [1] * 5000})
    (folder / "many-rows.json").write_text(json.dumps(rows))
    # at the limits: MAX_CONTACTS contacts on a circle, 4096 (loose) constraint rows
    ring = dict(good, contacts=[{"name": f"c{i}", "position": [5 * math.cos(i), 5 * math.sin(i),
                                                               0.01 * (i % 5)],
                                 "normal": [0.01 * (i % 3), 0, 1]} for i in range(MAX_CONTACTS)])
    (folder / "max-contacts.json").write_text(json.dumps(ring))
    rows = dict(good, linear_constraints={"A": [[0] * 8 + [1]] * 4096, "b": [1e9] * 4096})
    (folder / "max-rows.json").write_text(json.dumps(rows))
    return folder


def _fill(argv: list[str], big: Path, tmp: Path) -> list[str]:
    return [a.replace("{corpus}", str(CORPUS)).replace("{big}", str(big))
            .replace("{tmp}", str(tmp / "out")) for a in argv]


def _python_warnings(caplog: pytest.LogCaptureFixture) -> list[str]:
    """Numeric warnings (numpy's RuntimeWarning) and warnings of forcedist's own code that
    the command caught: it logs every warning (-v shows them) and prints none, but these
    mean a value reached numpy unchecked.  A solver back-end's own UserWarning on an
    infeasible problem (OSQP's "primal infeasible") is its business, and logged."""
    found = []
    for r in caplog.records:
        text = r.getMessage()
        if r.name == "forcedist.cli" and text.startswith("python warning") and (
                "RuntimeWarning" in text
                or ("/forcedist/" in text and "site-packages" not in text)):
            found.append(text)
    return found


def _run(argv: list[str], capsys: pytest.CaptureFixture[str],
         caplog: pytest.LogCaptureFixture) -> tuple[int, str, str]:
    caplog.set_level(logging.DEBUG, logger="forcedist.cli")
    code = main(argv)
    captured = capsys.readouterr()
    for text in (captured.out, captured.err):
        assert "Traceback" not in text and "Warning" not in text
    assert _python_warnings(caplog) == []
    return code, captured.out, captured.err


def _one_error_line(err: str, fragment: str) -> None:
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("forcedist: error: "), err
    assert fragment in err, err


def test_the_corpus_is_large_enough() -> None:
    assert len(BAD_STANCE_FILES) + len(BAD_FLAGS) >= 60
    assert len(BAD_STANCE_FILES) >= 60
    shipped = {p.name for p in CORPUS.iterdir() if p.name != "a-file"}
    used = {name for name, _ in BAD_STANCE_FILES} | {
        Path(a).name for argv in [*(f for f, _ in BAD_FLAGS), *DEFINITE] for a in argv}
    assert shipped <= used, f"corpus files no case uses: {sorted(shipped - used)}"


@pytest.mark.parametrize(("name", "fragment"), BAD_STANCE_FILES,
                         ids=[n or "folder" for n, _ in BAD_STANCE_FILES])
def test_bad_stance_file(name: str, fragment: str, big: Path, tmp_path: Path,
                         capsys: pytest.CaptureFixture[str],
                         caplog: pytest.LogCaptureFixture) -> None:
    path = name.replace("{big}", str(big)) if name.startswith("{big}") else str(CORPUS / name)
    code, out, err = _run(["solve", path, "-m", "min-max-force"], capsys, caplog)
    assert (code, out) == (2, "")
    _one_error_line(err, fragment)


@pytest.mark.parametrize(("argv", "fragment"), BAD_FLAGS,
                         ids=[" ".join(a)[:60] or "(none)" for a, _ in BAD_FLAGS])
def test_bad_flag(argv: list[str], fragment: str, big: Path, tmp_path: Path,
                  capsys: pytest.CaptureFixture[str], caplog: pytest.LogCaptureFixture) -> None:
    code, out, err = _run(_fill(argv, big, tmp_path), capsys, caplog)
    assert (code, out) == (2, "")
    _one_error_line(err, fragment)


@pytest.mark.parametrize("argv", DEFINITE, ids=[" ".join(a)[-50:] for a in DEFINITE])
def test_definite_answers_exit_0(argv: list[str], big: Path, tmp_path: Path,
                                 capsys: pytest.CaptureFixture[str],
                                 caplog: pytest.LogCaptureFixture) -> None:
    code, out, err = _run(_fill(argv, big, tmp_path), capsys, caplog)
    assert (code, err) == (0, "")
    assert out


def test_statuses_map_to_exit_codes(monkeypatch: pytest.MonkeyPatch,
                                    capsys: pytest.CaptureFixture[str],
                                    caplog: pytest.LogCaptureFixture) -> None:
    """0 for optimal, infeasible and unbounded; 3 as soon as one answer is inaccurate or error."""
    real = cli.solve
    for status, code in [("optimal", 0), ("infeasible", 0), ("unbounded", 0),
                         ("inaccurate", 3), ("error", 3)]:
        def fake(*args, status=status, **kwargs):  # type: ignore[no-untyped-def]
            solution = real(*args, **kwargs)
            return type(solution)(**{**solution.__dict__, "status": status})

        monkeypatch.setattr(cli, "solve", fake)
        assert _run(["solve", GOOD, "-m", "min-max-force"], capsys, caplog)[0] == code
        assert _run(["solve", GOOD, "-m", "min-max-force", "-s", "all"], capsys, caplog)[0] == code


def test_an_internal_error_is_one_line_and_exit_1(monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    def broken(args: object) -> int:
        raise ZeroDivisionError("division by zero\nsecond line")

    monkeypatch.setitem(cli.COMMANDS, "methods", (cli.COMMANDS["methods"][0], broken))
    assert main(["methods"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("forcedist: internal error: ZeroDivisionError: division by zero")
    assert main(["-v", "methods"]) == 1  # -v: the traceback, then the same line
    err = capsys.readouterr().err
    assert "Traceback" in err and err.splitlines()[-1].startswith("forcedist: internal error")


def test_warnings_are_logged_not_printed(monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str],
                                         caplog: pytest.LogCaptureFixture) -> None:
    import warnings

    def noisy(args: object) -> int:
        warnings.warn("overflow encountered", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setitem(cli.COMMANDS, "robots", (cli.COMMANDS["robots"][0], noisy))
    caplog.set_level(logging.DEBUG, logger="forcedist.cli")
    assert main(["robots"]) == 0
    captured = capsys.readouterr()
    assert "overflow" not in captured.out + captured.err
    assert any("RuntimeWarning: overflow encountered" in m for m in _python_warnings(caplog))


def test_version_and_help(capsys: pytest.CaptureFixture[str]) -> None:
    import forcedist

    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"forcedist {forcedist.__version__}\n"
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for code, text in cli.EXIT_CODES.items():
        assert f"  {code}  {text}" in out
    assert "docs/stance-format.md" in out
    assert main(["solve", "--help"]) == 0
    assert "docs/stance-format.md" in capsys.readouterr().out


def test_methods_options_lists_every_option_of_every_method(
        capsys: pytest.CaptureFixture[str]) -> None:
    from forcedist import get_formulation, method_names

    assert main(["methods", "--options"]) == 0
    lines = capsys.readouterr().out.splitlines()
    for name in method_names():
        for key, text in get_formulation(name).options.items():
            assert any(line.split()[:2] == ["-o", key] and line.endswith(text)
                       for line in lines), (name, key)


# ----- real processes: nothing reaches the terminal past the command -------------
def _process(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "forcedist", *argv], capture_output=True,
                          text=True, check=False, cwd=cwd, timeout=120)


@pytest.mark.parametrize(("argv", "code", "fragment"), [
    (["solve", str(CORPUS / "utf16-bom.json"), "-m", "min-max-force"], 2, "UTF-16"),
    (["solve", str(CORPUS / "name-surrogate.json"), "-m", "equilibrating"], 2, "Unicode"),
    (["walk", "--out", str(CORPUS / "a-file")], 2, "not a folder"),
    (["walk", "--out", "{tmp}", "-r", str(CORPUS / "bad-joint.urdf")], 2, "unnamed joint"),
    (["solve", str(CORPUS / "infeasible.json"), "-m", "min-max-force", "-s", "all"], 0, ""),
    (["--version"], 0, ""),
], ids=["utf16", "surrogate", "out-is-a-file", "urdfdom-output", "all-solvers", "version"])
def test_in_a_real_process(argv: list[str], code: int, fragment: str, tmp_path: Path) -> None:
    run = _process(*[a.replace("{tmp}", str(tmp_path / "out")) for a in argv], cwd=tmp_path)
    assert run.returncode == code, run.stderr
    assert "Traceback" not in run.stdout + run.stderr and "Warning" not in run.stdout + run.stderr
    if code == 2:
        _one_error_line(run.stderr, fragment)
    else:
        assert run.stderr == "" and run.stdout


def test_internal_error_in_a_real_process(tmp_path: Path) -> None:
    code = ("import sys; from forcedist import cli\n"
            "def broken(args): raise KeyError('boom')\n"
            "cli.COMMANDS['robots'] = (cli.COMMANDS['robots'][0], broken)\n"
            "sys.exit(cli.main(['robots']))\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False, timeout=120)
    assert run.returncode == 1
    assert run.stderr.startswith("forcedist: internal error: KeyError")
    assert run.stderr.count("\n") == 1


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this system")
def test_a_full_disk_is_one_line_and_exit_2() -> None:
    with open("/dev/full", "w") as full:
        run = subprocess.run([sys.executable, "-m", "forcedist", "methods"], stdout=full,
                             stderr=subprocess.PIPE, text=True, check=False, timeout=120)
    assert run.returncode == 2
    assert run.stderr == "forcedist: error: cannot write the output: No space left on device\n"


def test_the_readme_and_the_format_list_the_exit_codes() -> None:
    root = Path(__file__).parents[2]
    for doc in (root / "README.md", root / "docs" / "stance-format.md"):
        text = doc.read_text()
        for code in cli.EXIT_CODES:
            assert f"\n| {code} | " in text, (doc.name, code)
