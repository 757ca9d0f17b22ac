"""The generated statements follow the numbers they are given."""

from __future__ import annotations

import numpy as np

from cdprlab.report import findings as fnd

BASE = {k: 1.0 for k in fnd.LOWER_IS_BETTER}


def test_verdict_and_relative():
    assert fnd.verdict(2.0, 1.0) == "lower" and fnd.verdict(1.0, 2.0) == "higher"
    assert fnd.verdict(1.0, 1.0 + 0.5 * fnd.TIE) == "about the same"
    assert fnd.verdict(1.0, float("inf")) == "higher"
    assert fnd.relative(2.0, 1.0) == -0.5


def test_compare_cases_words_follow_numbers():
    better = {**BASE, "rmse": 0.5, "chattering": 2.0}
    out = {f.text.split(":")[0]: f.kind for f in fnd.compare_cases(BASE, better, "A", "B", "with disturbance")}
    assert out["With disturbance, B has a lower RMSE of the position error than A"] == "better"
    assert out["With disturbance, B has a higher chattering index than A"] == "not-better"
    assert out["With disturbance, B and A have about the same IAE"] == "not-better"
    # swapping the inputs swaps the words
    swapped = [f.text for f in fnd.compare_cases(better, BASE, "B", "A", "x")]
    assert any("A has a higher RMSE of the position error than B" in t for t in swapped)


def test_paper_claim_direction():
    assert "is reproduced" in fnd.paper_claim({"rmse": 2.0}, {"rmse": 1.0}, "I", "II").text
    assert "not reproduced" in fnd.paper_claim({"rmse": 1.0}, {"rmse": 2.0}, "I", "II").text
    assert "less than" in fnd.paper_claim({"rmse": 1.0}, {"rmse": 1.0}, "I", "II").text


def test_fmt_units():
    assert fnd.fmt("rmse", 0.00109) == "1.09 mm"
    assert fnd.fmt("settling_time", float("inf")) == "∞"


class _Sweep:
    """A stand-in with the GainSweep interface and known numbers."""

    alphas = (1.0, 0.8)
    lambda_factors = (1.0, 2.0)
    k_factors = (0.5, 1.0)
    eq43_bound = 2.0
    k0_min_eig = 3.0

    def __init__(self):
        self._rmse = np.array([[[4.0, 1.0], [3.0, 1.0]], [[3.0, 2.0], [3.0, np.nan]]])
        self.flags = np.zeros((2, 2, 2), bool)
        self.flags[1, 0, 1] = True

    def metric(self, name):
        return self._rmse if name == "rmse" else np.ones((2, 2, 2))


def test_gain_sweep_counts():
    texts = [f.text for f in fnd.gain_sweep_findings(_Sweep())]
    # alpha = 0.8 lower at (0,0) only; higher at (0,1); same at (1,0); (1,1) did not complete
    assert any(
        "lower RMSE than α = 1 at 1 of 4 gain pairs, a higher one at 1, and about the same" in t and "at 1." in t
        for t in texts
    )
    assert any("α = 0.8: 1 of 4 runs did not complete" in t for t in texts)
    assert any("lowest RMSE on the grid is 1,000 mm" in t and "Λ = 1 Λ0, K = 1 K0" in t for t in texts)
    # eq. (43): column K/K0 = 0.5 has lambda_min = 1.5 <= 2 -> median 3.0 against median of (1, 1, 2) = 1
    assert any("median RMSE is 3,000 mm, against 1,000 mm" in t for t in texts)
