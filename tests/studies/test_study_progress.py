"""The progress line: a rate over a sliding window, so bursts do not swing the ETA."""

from __future__ import annotations

from forcedist.studies.progress import Rate, clock


def test_clock() -> None:
    assert clock(0) == "0:00" and clock(59.6) == "1:00" and clock(3725) == "1:02:05"


def test_the_rate_of_bursts_is_steady() -> None:
    """2,000-row chunks every 5 s (400 rows/s) after a 3 s start-up: 120,000 rows."""
    rate = Rate(0, now=0.0)
    done = 0
    for k in range(1, 61):
        t = 3.0 + 5.0 * k
        done += 2000
        rate.add(done, now=t)
        if t < 60:
            continue
        for probe in (t, t + 2.5, t + 4.9):  # what the line shows between two chunks
            eta = (120_000 - done) / rate.rate(now=probe)
            truth = (120_000 - done) / 400.0
            assert abs(eta - truth) <= 0.15 * truth + 1e-9, (t, probe, eta, truth)


def test_the_rate_follows_a_change_of_pace() -> None:
    rate = Rate(0, now=0.0)
    for t in range(1, 301):  # 1,000 rows/s for 5 min, then 100 rows/s
        rate.add(1000 * t, now=float(t))
    for t in range(301, 601):
        rate.add(300_000 + 100 * (t - 300), now=float(t))
    assert 80 < rate.rate(now=600.0) < 200  # the window (half the run) holds the slow part
