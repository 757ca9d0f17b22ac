"""Every preset (and variants reaching each controller, Caputo method, allocation method and
sensing option) gives the results saved before the component core (tests/baseline/, written
by tests/baseline/make_baseline.py from commit 92505f9; the presets of make_baseline.LATER_BASELINE
from the merge that introduced them).

Time series: per channel, max_k |a_k - b_k| / max(max_k |b_k|, FLOOR) <= 1e-9, with FLOOR =
1e-6 in the channel's SI unit (m, rad, m/s, N, N m, s): a channel whose whole range is below
1e-6 (a zero moment, a platform angle that stays at 0) is compared absolutely to 1e-15, the
rounding of the O(1) quantities it is computed from. Metrics and accumulators: the same
relative 1e-9 with a floor of 1e-12 (NaN and inf must match exactly). Counters, status and
events must match exactly: they are integers and decisions. The tolerance is not 0 so that the
arithmetic may be reordered (a refactor), and far below any physical effect (the FO-SMC's
sign switching would amplify any larger difference within a run). Events: the same kinds, times,
cables and reasons, their values to the same 1e-9.

A few cases amplify any rounding change beyond 1e-9 (the same happens to them when one constant moves by one
ulp: ``make_baseline.py --ulp``); after an exact rewrite of the arithmetic they are re-saved, and
make_baseline.RESAVED records when, why and what the two measures of its docstring read on the code before.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent / "baseline"
sys.path.insert(0, str(HERE))
import make_baseline  # noqa: E402

RTOL = 1e-9
FLOOR = 1e-6
METRIC_FLOOR = 1e-12
CASES = make_baseline.cases()


_relative = make_baseline.relative


def _close_values(a: np.ndarray, b: np.ndarray, floor: float) -> bool:
    same_special = (np.isnan(a) == np.isnan(b)).all() and (np.isinf(a) == np.isinf(b)).all()
    fin = np.isfinite(b)
    if not same_special or not (a[~fin & ~np.isnan(b)] == b[~fin & ~np.isnan(b)]).all():
        return False
    return bool((np.abs(a[fin] - b[fin]) <= RTOL * np.maximum(np.abs(b[fin]), floor)).all())


def _same_events(now: list[dict], saved: list[dict]) -> None:
    """Same events in the same order: kinds, times, cables and reasons exactly, values to 1e-9 relative."""
    assert len(now) == len(saved)
    for a, b in zip(now, saved, strict=True):
        assert {k: v for k, v in a.items() if k != "value"} == {k: v for k, v in b.items() if k != "value"}
        if "value" in b:
            assert abs(a["value"] - b["value"]) <= RTOL * max(abs(b["value"]), METRIC_FLOOR), (a, b)


def test_every_preset_has_a_baseline():
    from cdprlab.experiment import preset_names

    for name in preset_names():
        assert (HERE / f"{name}.npz").is_file(), name
    assert set(make_baseline.RESAVED) <= set(CASES)  # the re-saved record names real cases


@pytest.mark.parametrize("case", list(CASES))
def test_same_results_as_before_the_component_core(case):
    saved = np.load(HERE / f"{case}.npz")
    preset, overrides, every = CASES[case]
    now = make_baseline.run_case(preset, overrides, every)
    assert str(now["status"]) == str(saved["status"])
    _same_events(json.loads(str(now["events"])), json.loads(str(saved["events"])))
    # counters and metrics added since the baseline (sensing: fk_failed_steps, estimation_*) are
    # appended; the saved ones must keep their order and values, the new counters must be 0
    k = len(saved["counter_names"])
    assert list(now["counter_names"])[:k] == list(saved["counter_names"])
    np.testing.assert_array_equal(now["counter_values"][:k], saved["counter_values"])
    assert not np.any(now["counter_values"][k:])
    for key in make_baseline.SERIES:
        assert now[key].shape == saved[key].shape, key
        worst = _relative(now[key], saved[key], FLOOR)
        assert (worst <= RTOL).all(), f"{key}: relative difference {worst.max():.3g}"
    for names, values in (("metric_names", "metric_values"), ("acc_names", "acc_values")):
        k = len(saved[names])
        assert list(now[names])[:k] == list(saved[names])
        assert _close_values(now[values][:k], saved[values], METRIC_FLOOR), dict(
            zip(now[names][:k], now[values][:k] - saved[values], strict=True)
        )


def test_the_comparison_can_fail():
    """A change of one part in 1e8 in one channel is caught; rounding-level noise is not."""
    b = np.linspace(0.0, 0.3, 100).reshape(50, 2)
    assert (_relative(b * (1 + 1e-15), b, FLOOR) <= RTOL).all()
    a = b.copy()
    a[10, 1] *= 1 + 1e-8
    assert not (_relative(a, b, FLOOR) <= RTOL).all()
    assert not _close_values(np.array([np.nan]), np.array([1.0]), METRIC_FLOOR)
