"""The study's worker processes share the kernel's threads (forcedist.kernel.threads)."""

from __future__ import annotations

import pytest

from forcedist.studies.pool import LocalPool


@pytest.mark.parametrize(("given", "workers", "each"), [("4", 2, 2), ("2", 2, 1), ("3", 1, 3),
                                                        ("1", 4, 1)])
def test_workers_share_the_threads(monkeypatch: pytest.MonkeyPatch, given: str, workers: int,
                                   each: int) -> None:
    """FORCEDIST_THREADS (else the cores) divided among the workers, at least one each;
    every worker is started with that count (a replacement takes the one it replaces)."""
    monkeypatch.setenv("FORCEDIST_THREADS", given)
    pool = LocalPool(workers)
    try:
        assert pool.threads == each
        assert len(pool.workers) == workers
        assert all(w.threads == each for w in pool.workers)
    finally:
        pool.close()
