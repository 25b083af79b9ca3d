"""The stance format's strict reading and its limits (docs/stance-format.md, Limits)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import forcedist
from forcedist import Contact, Stance
from forcedist.errors import InputError, StanceError, StanceFormatError, UnknownFrictionError
from forcedist.model import limits
from forcedist.model.friction import MAX_FACETS, MIN_FACETS, get_friction

DOC = Path(__file__).parents[2] / "docs" / "stance-format.md"


def _three(**top: object) -> dict:
    data: dict = {"contacts": [{"name": n, "position": p, "normal": [0, 0, 1]}
                               for n, p in (("a", [1, 1, 0]), ("b", [1, -1, 0]),
                                            ("c", [-1, 0, 0]))],
                  "mu": 0.5, "wrench": [0, 0, 100, 0, 0, 0]}
    data.update(top)
    return data


def _doc_number(x: float) -> str:
    return f"{x:g}" if x < 1000 else f"1e{round(np.log10(x))}"


def test_the_documented_limits_are_the_code_s() -> None:
    text = DOC.read_text()
    section = text[text.index("## Limits"):text.index("## Foot frame")]
    for kind, (bound, _unit) in limits.LIMITS.items():
        assert _doc_number(bound) in section, kind
    for value in (limits.MAX_FILE_BYTES, limits.MAX_CONTACTS, limits.MAX_CONSTRAINT_ROWS,
                  limits.MAX_NAME_LENGTH, limits.MIN_NORMAL_LENGTH):
        assert (str(value) if isinstance(value, int) else f"{value:g}") in section
    assert f"K from {MIN_FACETS} to {MAX_FACETS}" in text
    rows = re.findall(r"^\| (\d) \| ", text[text.index("## Exit status"):], re.M)
    assert rows == ["0", "3", "2", "1"]


@pytest.mark.parametrize("kind", sorted(limits.LIMITS))
def test_each_limit_is_inclusive_and_named(kind: str) -> None:
    bound, unit = limits.LIMITS[kind]
    named = f"{bound:g}{' ' + unit if unit else ''}"
    assert limits.numbers([bound, -bound], ("k",), "x", kind).tolist() == [bound, -bound]
    with pytest.raises(StanceError, match=re.escape(f"beyond the limit {named} (")):
        limits.numbers([bound * (1 + 1e-12)], ("k",), "x", kind)


def test_booleans_and_strings_are_not_numbers_through_the_api_either() -> None:
    with pytest.raises(StanceFormatError, match="position must be numbers"):
        Contact("a", np.array([True, False, True]), [0, 0, 1])
    with pytest.raises(StanceFormatError, match="position must be numbers"):
        Contact("a", [1, True, 0], [0, 0, 1])  # numpy would make this [1, 1, 0]
    with pytest.raises(StanceFormatError, match="mu must be a JSON number"):
        Contact("a", [1, 1, 0], [0, 0, 1], mu=np.bool_(True))
    with pytest.raises(StanceFormatError, match="mu must be a JSON number"):
        Stance.from_dict(_three(mu="0.5"))
    ok = Contact("a", np.array([1, 2, 3], dtype=np.int32), [0, 0, 1], mu=np.float32(0.5))
    assert ok.position.tolist() == [1.0, 2.0, 3.0] and ok.mu == 0.5


@pytest.mark.parametrize(("text", "match"), [
    ('{"mu": NaN}', "NaN is not a JSON number"),
    ('{"mu": 1e999}', "out of range"),
    ('{"mu": 1, "mu": 2}', "key 'mu' is given twice"),
    ('{"contacts": [' + "1" * 21 + "]}", "out of range"),
    ('{"a": ' + "[" * 50_000 + "]" * 50_000 + "}", "nested too deeply"),
])
def test_strict_json(text: str, match: str) -> None:
    with pytest.raises(StanceFormatError, match=match):
        Stance.from_json(text)


@pytest.mark.parametrize(("raw", "match"), [
    (b"\xef\xbb\xbf{}", "UTF-8 byte-order mark"),
    ("{}".encode("utf-16"), "UTF-16 byte-order mark"),
    ("{}".encode("utf-16-be"), "NUL bytes"),
    (b'{"contacts": ["\xe9"]}', r"not UTF-8 \(byte 0xe9 at offset 15\)"),
    (b"   ", "is empty"),
])
def test_stance_files_are_utf8_without_bom(raw: bytes, match: str, tmp_path: Path) -> None:
    path = tmp_path / "s.json"
    path.write_bytes(raw)
    with pytest.raises(StanceFormatError, match=match):
        Stance.from_json(path)


def test_within_the_limits_a_stance_loads_and_round_trips() -> None:
    data = _three(wrench=[0, 0, 1e9, 1e15, -1e15, 0], mu=100)
    data["contacts"][0].update(position=[1e6, -1e6, 0], max_normal_force=1e9, name="é" * 64)
    stance = Stance.from_dict(data)
    assert Stance.from_json(stance.to_json()) == stance
    many = {"contacts": [{"position": [np.cos(i), np.sin(i), 0], "normal": [0, 0, 1]}
                         for i in range(limits.MAX_CONTACTS)], "mu": 0.5,
            "wrench": [0, 0, 1, 0, 0, 0]}
    assert Stance.from_dict(many).n == limits.MAX_CONTACTS
    many["contacts"].append({"position": [9, 9, 0], "normal": [0, 0, 1]})
    with pytest.raises(StanceError, match=f"at most {limits.MAX_CONTACTS} contacts"):
        Stance.from_dict(many)
    assert json.loads(stance.to_json())["mu"] == 100


def test_a_body_load_beyond_the_force_limit_is_refused_without_overflow() -> None:
    body = {"mass": 1e7, "com": [1e6, 0, 0], "inertia": np.eye(3).tolist(),
            "acceleration": [1e3, 1e3, 1e3], "angular_velocity": [1e3, 1e3, 1e3]}
    data = _three(body=body)
    del data["wrench"]
    with pytest.raises(StanceError, match=r"wrench \(from body\): the force part"):
        Stance.from_dict(data)


def test_polyhedral_facets_from_3_to_64() -> None:
    assert get_friction(f"polyhedral-{MIN_FACETS}").name == "polyhedral-3"
    assert get_friction(f"polyhedral-{MAX_FACETS}-outer").name == "polyhedral-64-outer"
    assert get_friction("polyhedral-004").name == "pyramid"
    for k in ("2", "65", "100000", "9" * 5000):
        with pytest.raises(UnknownFrictionError, match="K from 3 to 64"):
            get_friction(f"polyhedral-{k}")
    with pytest.raises(UnknownFrictionError):
        get_friction(4)  # type: ignore[arg-type]


def test_a_closed_form_method_takes_no_solver() -> None:
    stance = Stance.from_dict(_three())
    for method in ("equilibrating", "pseudo-inverse", "variable-compliance"):
        with pytest.raises(InputError, match="closed-form: it takes no solver"):
            forcedist.solve(stance, method, solver="highs")
        assert forcedist.solve(stance, method).solver is None


def test_data_files_by_name_from_the_package() -> None:
    assert "asv-uneven.json" in forcedist.data.names()
    path = forcedist.data.path("asv-uneven.json")
    assert path.is_file() and Stance.from_json(path).n == 5
    with pytest.raises(InputError, match="unknown data file 'nope.json'; valid data files: "
                                         "asv-uneven.json"):
        forcedist.data.path("nope.json")
    with pytest.raises(InputError):
        forcedist.data.path("../model/__init__.py")
