"""Fixtures shared by the suite's folders."""

from __future__ import annotations

import sys

import pytest

import forcedist  # noqa: F401 - forcedist.solve (the module) is loaded by the package


@pytest.fixture
def every_group_batched(monkeypatch: pytest.MonkeyPatch) -> None:
    """``solve_many`` solves every group of an optimiser as a batch, however small
    (``forcedist.solve.BATCH_FROM``'s, ``BATCH_FROM_METHOD``'s and ``BATCH_FROM_ARRAYS`` =
    2): for the tests of the
    batch path, whose lists are shorter than the size from which it is the faster."""
    module = sys.modules["forcedist.solve"]
    monkeypatch.setattr(module, "BATCH_FROM", dict.fromkeys(module.BATCH_FROM, 2))
    monkeypatch.setattr(module, "BATCH_FROM_METHOD", dict.fromkeys(module.BATCH_FROM_METHOD, 2))
    monkeypatch.setattr(module, "BATCH_FROM_ARRAYS", 2)
