"""100,200 rows, SIGKILL at three random moments, resume: no row lost, none twice.

The study: 100 stance files, three closed-form methods under the pyramid and the
cone, 167 repeats (100 x 6 x 167 = 100,200 rows), run by the ``forcedist study``
command.  Each of the first three runs is killed (the whole process group,
SIGKILL) at a random moment after it committed one or two new parts; the fourth
completes.  The table must hold every row key once, every row solved.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from studies.study_helpers import write_stances

import forcedist
from forcedist.studies import ROW_KEY, load
from forcedist.studies.dataset import read_manifest

pytestmark = pytest.mark.timeout(300)  # about 12 s with the batched closed forms

STANCES, REPEATS = 100, 167
METHODS = ("equilibrating", "pseudo-inverse", "variable-compliance")
FRICTIONS = ("pyramid", "cone")
SPEC = f"""
name = "kill"
repeats = {REPEATS}
[[cases]]
name = "many"
stances = "stances"
""" + "".join(f'[[formulations]]\nmethod = "{m}"\nfriction = ["pyramid", "cone"]\n'
              for m in METHODS)


def _parts(out: Path) -> int:
    manifest = read_manifest(out / "results")
    return len(manifest.parts) if manifest is not None else 0


def test_three_kills_lose_and_duplicate_nothing(tmp_path: Path) -> None:
    write_stances(tmp_path / "stances", STANCES)
    spec = tmp_path / "kill.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "forcedist", "study", str(spec), "--out", str(out),
               "--no-report"]
    rng = random.Random(14)
    for _ in range(3):
        before = _parts(out)
        wanted = before + rng.choice((1, 2))
        proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 300
        while proc.poll() is None and _parts(out) < wanted and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 1.0))
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        assert not (out / "results.parquet").exists() or proc.returncode == 0
    final = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)
    assert final.returncode == 0, final.stderr[-2000:]

    table = load(out, columns=[*ROW_KEY, "status", "verified", "load", "fz.L1", "objective"])
    assert len(table) == STANCES * len(METHODS) * len(FRICTIONS) * REPEATS
    assert not table.duplicated(list(ROW_KEY)).any()
    keys = set(zip(table.stance_id, table.method, table.friction, table.repeat, strict=True))
    assert keys == {(s, m, f, r) for s in range(STANCES) for m in METHODS for f in FRICTIONS
                    for r in range(REPEATS)}
    assert (table.status == "optimal").all()
    # the numbers are forcedist.solve's, whichever run solved them
    files = sorted((tmp_path / "stances").glob("*.json"))
    for i in random.Random(1).sample(range(len(table)), 20):
        row = table.iloc[i]
        stance = forcedist.Stance.from_json(files[int(row.stance_id)])
        sol = forcedist.solve(stance, str(row.method), friction=str(row.friction))
        np.testing.assert_allclose(row["fz.L1"], sol.forces[0, 2], rtol=1e-9)
        assert row.verified == sol.verified
    manifest = read_manifest(out / "results")
    assert manifest is not None and manifest.rows == len(table)
    assert sorted(p.name for p in (out / "results").glob("part-*")) == sorted(manifest.parts)
    runs = json.loads((out / "meta.json").read_text())["runs"]
    assert [r["run"]["completed"] for r in runs] == [False, False, False, True]  # mid-run
    assert 0 < runs[1]["run"]["skipped"] < runs[2]["run"]["skipped"] < len(table)
