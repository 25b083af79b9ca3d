"""Chunks: the same cells (variant x repeat) of consecutive cases, about CHUNK_ROWS rows."""

from __future__ import annotations

from forcedist.studies.cases import CaseSource
from forcedist.studies.tasks import Cell, make_chunks
from forcedist.studies.variants import Variant


def _case(name: str, n: int) -> CaseSource:
    return CaseSource(name, "", "", -1, "", ("L1",), tuple(float(i) for i in range(n)),
                      ("file",) * n, ("",) * n, (3,) * n)


CELLS = [Cell(Variant(m, "pyramid", "", s, "default"), r)
         for m, s in (("lp", "clarabel"), ("lp", "highs"), ("closed", "")) for r in (0, 1)]


def test_the_chunks_of_a_big_case_take_every_kth_cell() -> None:
    cases = [_case("a", 50), _case("b", 400)]
    chunks = make_chunks(cases, CELLS, lambda k: False, study="s", legs=["L1"],
                         chunk_rows=120)
    # case a: 120 // 50 = 2 cells a chunk; case b: 400 > 120, one cell a chunk
    assert [(c.name, len(c.cells)) for c in chunks] == [("a", 2)] * 3 + [("b", 1)] * 6
    assert [c.index for c in chunks] == list(range(9))
    assert [c.cells for c in chunks[:3]] == [(CELLS[0], CELLS[3]), (CELLS[1], CELLS[4]),
                                             (CELLS[2], CELLS[5])]
    assert [c.cells[0] for c in chunks[3:]] == CELLS
    assert sum(c.rows for c in chunks) == 6 * (50 + 400)
    assert chunks[0].keys() == [("a", "lp", "pyramid", "", "clarabel", "default", 0),
                                ("a", "lp", "pyramid", "", "highs", "default", 1)]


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


def test_small_cases_share_a_chunk() -> None:
    cases = [_case(name, 10) for name in "abcd"]  # 60 rows a case
    chunks = make_chunks(cases, CELLS, lambda k: False, study="s", legs=["L1"],
                         chunk_rows=130)
    assert [[c.name for c in ch.cases] for ch in chunks] == [["a", "b"], ["c", "d"]]
    assert chunks[0].rows == 120 and chunks[0].name == "a (+1 cases)"
    assert [u[0].name for u in chunks[0].units] == ["a"] * 6 + ["b"] * 6
    assert chunks[0].keys()[6] == ("b", "lp", "pyramid", "", "clarabel", "default", 0)
    # a case whose pending cells differ (resumed) starts a chunk of its own
    done = {("b", "closed", "pyramid", "", "", "default", 1)}
    split = make_chunks(cases, CELLS, done.__contains__, study="s", legs=["L1"],
                        chunk_rows=130)
    assert [[c.name for c in ch.cases] for ch in split] == [["a"], ["b"], ["c", "d"]]
    assert len(split[1].cells) == 5
