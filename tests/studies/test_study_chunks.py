"""Chunks: consecutive cells (variant x repeat) of one case, about CHUNK_ROWS rows each."""

from __future__ import annotations

from forcedist.studies.cases import CaseSource
from forcedist.studies.tasks import Cell, make_chunks
from forcedist.studies.variants import Variant


def _case(name: str, n: int) -> CaseSource:
    return CaseSource(name, "", "", -1, "", ("L1",), tuple(float(i) for i in range(n)),
                      ("file",) * n, ("",) * n, (3,) * n)


CELLS = [Cell(Variant(m, "pyramid", "", s, "default"), r)
         for m, s in (("lp", "clarabel"), ("lp", "highs"), ("closed", "")) for r in (0, 1)]


def test_chunks_hold_consecutive_cells_of_one_case() -> None:
    cases = [_case("a", 50), _case("b", 400)]
    chunks = make_chunks(cases, CELLS, lambda k: False, study="s", legs=["L1"],
                         chunk_rows=120)
    # case a: 120 // 50 = 2 cells a chunk; case b: 400 > 120, one cell a chunk
    assert [(c.case.name, len(c.cells)) for c in chunks] == [("a", 2)] * 3 + [("b", 1)] * 6
    assert [c.index for c in chunks] == list(range(9))
    assert [cell for c in chunks[:3] for cell in c.cells] == CELLS
    assert sum(c.rows for c in chunks) == 6 * (50 + 400)
    assert chunks[0].keys() == [("a", "lp", "pyramid", "", "clarabel", "default", 0),
                                ("a", "lp", "pyramid", "", "clarabel", "default", 1)]


def test_done_cells_are_left_out() -> None:
    cases = [_case("a", 10)]
    done = {("a", "lp", "pyramid", "", "highs", "default", 1),
            ("a", "closed", "pyramid", "", "", "default", 0)}
    chunks = make_chunks(cases, CELLS, done.__contains__, study="s", legs=["L1"])
    assert len(chunks) == 1
    assert [c.key("a") for c in chunks[0].cells] == [
        k for k in (c.key("a") for c in CELLS) if k not in done]
    everything = {c.key("a") for c in CELLS}
    assert make_chunks(cases, CELLS, everything.__contains__, study="s", legs=["L1"]) == []
