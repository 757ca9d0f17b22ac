"""Plain statements generated from the computed numbers: nothing here is written about a result
by hand; every sentence compares numbers passed in and picks its words from the comparison.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

TIE = 0.01  # two values whose relative difference is below 1 % are called "about the same"

# metric -> (name, scale, unit) for the text; all of these are "lower is better"
LOWER_IS_BETTER: dict[str, tuple[str, float, str]] = {
    "rmse": ("RMSE of the position error", 1e3, "mm"),
    "rmse_tracking": ("RMSE of the position error after t = 2 s", 1e3, "mm"),
    "max_error": ("largest position error", 1e3, "mm"),
    "max_error_tracking": ("largest position error after t = 2 s", 1e3, "mm"),
    "iae": ("IAE", 1e3, "mm s"),
    "rmse_phi": ("RMSE of the orientation error", 1e3, "mrad"),
    "settling_time": ("settling time (1 mm)", 1.0, "s"),
    "chattering": ("chattering index", 1.0, "N m"),
    "effort": ("control effort", 1.0, "N² m² s"),
    "hf_share": ("high-frequency share of u", 100.0, "%"),
}


def fmt(metric: str, value: float) -> str:
    """A metric's value with its unit, e.g. fmt("rmse", 0.00109) -> "1.09 mm"."""
    _, scale, unit = LOWER_IS_BETTER.get(metric, (metric, 1.0, ""))
    if not np.isfinite(value):
        return "∞" if value > 0 else "n/a"
    return f"{number(value * scale)} {unit}".strip()


def number(x: float) -> str:
    """3 significant digits, or a whole number with thousands separators from 1000 on."""
    return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"


def relative(a: float, b: float) -> float:
    """(b - a) / |a|; nan when undefined."""
    if not (np.isfinite(a) and np.isfinite(b)) or a == 0:
        return float("nan")
    return (b - a) / abs(a)


def verdict(a: float, b: float, tie: float = TIE) -> str:
    """ "lower", "higher" or "about the same": b compared with a."""
    r = relative(a, b)
    if not np.isfinite(r):
        if np.isfinite(a) and not np.isfinite(b):
            return "higher"
        if np.isfinite(b) and not np.isfinite(a):
            return "lower"
        return "about the same" if a == b else "not comparable"
    if abs(r) < tie:
        return "about the same"
    return "lower" if r < 0 else "higher"


@dataclass
class Finding:
    text: str
    kind: str = "neutral"  # "better" (fractional better), "not-better" (fractional not better), "neutral", "warning"


def compare_cases(
    m1: Mapping[str, float],
    m2: Mapping[str, float],
    name1: str,
    name2: str,
    condition: str,
    metrics: Sequence[str] = tuple(LOWER_IS_BETTER),
) -> list[Finding]:
    """One sentence per metric: how case 2 compares with case 1 under ``condition``."""
    out = []
    for key in metrics:
        a, b = float(m1[key]), float(m2[key])
        v = verdict(a, b)
        label = LOWER_IS_BETTER[key][0]
        r = relative(a, b)
        pct = f" ({r * 100:+.1f} %)" if np.isfinite(r) else ""
        if v == "about the same":
            text = (
                f"{condition.capitalize()}, {name2} and {name1} have about the same {label}: "
                f"{fmt(key, b)} against {fmt(key, a)}{pct}."
            )
            kind = "not-better"
        else:
            text = (
                f"{condition.capitalize()}, {name2} has a {v} {label} than {name1}: "
                f"{fmt(key, b)} against {fmt(key, a)}{pct}."
            )
            kind = "better" if v == "lower" else "not-better"
        out.append(Finding(text, kind))
    return out


def disturbance_effect(disturbed: Mapping[str, float], undisturbed: Mapping[str, float], name: str) -> Finding:
    a, b = float(undisturbed["rmse"]), float(disturbed["rmse"])
    v = verdict(a, b)
    r = relative(a, b)
    if v == "about the same":
        return Finding(
            f"The disturbance leaves the RMSE of {name} about the same ({fmt('rmse', b)} against {fmt('rmse', a)})."
        )
    word = "raises" if v == "higher" else "lowers"
    return Finding(
        f"The disturbance {word} the RMSE of {name} by {abs(r) * 100:.1f} % ({fmt('rmse', a)} → {fmt('rmse', b)})."
    )


def tension_findings(runs: Mapping[str, Any], t_min: float) -> list[Finding]:
    """runs: label -> (metrics, counters)."""
    out = []
    label, (m, _) = min(runs.items(), key=lambda kv: kv[1][0]["tension_min"])
    low = float(m["tension_min"])
    if low >= t_min:
        out.append(
            Finding(
                f"The lowest cable tension over these runs is {low:.3g} N ({label}), "
                f"above t_min = {t_min:g} N: no cable went slack."
            )
        )
    else:
        out.append(
            Finding(
                f"The lowest cable tension over these runs is {low:.3g} N ({label}), below t_min = {t_min:g} N.",
                "warning",
            )
        )
    for lab, (_m, c) in runs.items():
        parts = []
        if c["slack_samples"]:
            parts.append(f"{c['slack_samples']} samples with a slack cable")
        if c["infeasible_steps"]:
            parts.append(f"{c['infeasible_steps']} infeasible allocations")
        if c["saturated_steps"]:
            parts.append(f"{c['saturated_steps']} steps with a saturated drive")
        if parts:
            out.append(Finding(f"{lab}: " + ", ".join(parts) + ".", "warning"))
    if len(out) == 1:
        out.append(Finding("None of these runs had a slack cable, an infeasible allocation or a saturated drive."))
    return out


def paper_claim(m1: Mapping[str, float], m2: Mapping[str, float], name1: str, name2: str) -> Finding:
    """The paper's claim (Section IV): with 0 < alpha < 1 tracking surpasses alpha = 1 (under disturbance)."""
    v = verdict(float(m1["rmse"]), float(m2["rmse"]))
    r = relative(float(m1["rmse"]), float(m2["rmse"]))
    head = "The paper reports that with 0 < α < 1 the tracking surpasses the integer-order controller (α = 1). "
    tail = ""
    if "rmse_tracking" in m1 and "rmse_tracking" in m2:
        a, b = float(m1["rmse_tracking"]), float(m2["rmse_tracking"])
        vt, rt = verdict(a, b), relative(a, b)
        tail = (
            f" The RMSE over the whole run includes the start (the initial offset); after t = 2 s "
            f"(the steady tracking) {name2} has "
            + (
                f"a {abs(rt) * 100:.1f} % {vt} RMSE than {name1} ({fmt('rmse', b)} against {fmt('rmse', a)})"
                if vt in ("lower", "higher")
                else f"about the same RMSE as {name1} ({fmt('rmse', b)} against {fmt('rmse', a)})"
            )
            + (": the same direction." if vt == v else ": not the same direction.")
        )
    if v == "lower":
        return Finding(
            head + f"Here, with disturbance, {name2} has a {abs(r) * 100:.1f} % lower RMSE than {name1}: "
            "the direction of the claim is reproduced." + tail,
            "better",
        )
    if v == "higher":
        return Finding(
            head + f"Here, with disturbance, {name2} has a {abs(r) * 100:.1f} % higher RMSE than {name1}: "
            "the claim is not reproduced." + tail,
            "not-better",
        )
    return Finding(
        head + f"Here, with disturbance, the RMSE of {name2} and {name1} differ by less than {TIE * 100:g} %: "
        "no difference to report." + tail,
        "not-better",
    )


def condition_findings(conditions: Mapping[str, Mapping[str, Any]]) -> list[Finding]:
    """conditions: label -> paper_conditions(exp)."""
    out = []
    for label, cond in conditions.items():
        if not cond:
            continue
        sw = cond["switching_gain_43"]
        lam = sw["lambda_min_K"]
        est = sw["delta_max_estimate"]
        rel_est = ">" if lam > est else "≤"
        word = "holds" if sw["satisfied"] else "does not hold"
        if "delta_max_observed" in sw:
            seen = sw["delta_max_observed"]
            per = ", ".join(f"{k} {v:.3g}" for k, v in sw["delta_per_axis_observed"].items())
            text = (
                f"{label}: eq. (43) {word} with the uncertainty observed in the run: λ_min(K) = {lam:.3g} "
                f"{'>' if lam > seen else '≤'} Δ_max = {seen:.3g} (per axis: {per}; the true plant's "
                f"acceleration minus the nominal model's prediction for the applied torques). The estimate "
                f"made before the run along the desired path gives λ_min(K) {rel_est} Δ_max ≈ {est:.3g} ("
                + ("the same verdict" if sw["satisfied_estimate"] == sw["satisfied"] else "the other verdict")
                + "); it leaves out the internal force, which the controller's constant J cannot see, and the "
                "model error times the switching term."
            )
            if not sw["satisfied"]:
                text += " The condition is sufficient, not necessary: the run tracks nonetheless (see the RMSE)."
        else:
            text = (
                f"{label}: eq. (43) {word}: λ_min(K) = {lam:.3g} {rel_est} Δ_max ≈ {est:.3g} "
                "(the bound estimated along the desired path)."
            )
        out.append(Finding(text, "neutral" if sw["satisfied"] else "warning"))
        mt = cond["matignon_48"]
        word = "holds" if mt["satisfied"] else "does not hold"
        out.append(
            Finding(
                f"{label}: eq. (48) {word}: min |arg λ_i(−Λ)| = {mt['min_abs_arg']:.4g} rad "
                f"against απ/2 = {mt['bound']:.4g} rad.",
                "neutral" if mt["satisfied"] else "warning",
            )
        )
    return out


def gain_sweep_findings(sweep) -> list[Finding]:
    out: list[Finding] = []
    rmse = sweep.metric("rmse")
    chat = sweep.metric("chattering")
    n = rmse[0].size
    names = [f"α = {a:g}" for a in sweep.alphas]
    for c, name in enumerate(names):
        if np.isfinite(rmse[c]).any():
            i, j = np.unravel_index(np.nanargmin(rmse[c]), rmse[c].shape)
            out.append(
                Finding(
                    f"Gain sweep, {name}: the lowest RMSE on the grid is {fmt('rmse', rmse[c][i, j])} at "
                    f"Λ = {sweep.lambda_factors[i]:g} Λ0, K = {sweep.k_factors[j]:g} K0"
                    + (" (a run with slack or infeasible allocations)." if sweep.flags[c][i, j] else ".")
                )
            )
        valid = np.where(sweep.flags[c], np.nan, rmse[c])
        if sweep.flags[c].any() and np.isfinite(valid).any():
            i, j = np.unravel_index(np.nanargmin(valid), valid.shape)
            out.append(
                Finding(
                    f"Gain sweep, {name}: among the runs without slack or infeasible allocations the lowest RMSE is "
                    f"{fmt('rmse', valid[i, j])} at Λ = {sweep.lambda_factors[i]:g} Λ0, K = {sweep.k_factors[j]:g} K0."
                )
            )
        bad = int((~np.isfinite(rmse[c])).sum())
        if bad:
            out.append(Finding(f"Gain sweep, {name}: {bad} of {n} runs did not complete.", "warning"))
        flagged = int(sweep.flags[c].sum())
        if flagged:
            out.append(
                Finding(
                    f"Gain sweep, {name}: {flagged} of {n} runs had a slack cable or an infeasible allocation "
                    "(marked * in the maps; the rigid-cable model is not valid there).",
                    "warning",
                )
            )
    if len(sweep.alphas) == 2:
        for key, label in (("rmse", "RMSE"), ("chattering", "chattering index")):
            data = rmse if key == "rmse" else chat
            both = np.isfinite(data[0]) & np.isfinite(data[1])
            lower = int(np.sum(both & (data[1] < data[0] * (1 - TIE))))
            higher = int(np.sum(both & (data[1] > data[0] * (1 + TIE))))
            same = int(both.sum()) - lower - higher
            kind = "better" if lower > higher else "not-better"
            if higher and lower > higher:
                where = np.argwhere(both & (data[1] > data[0] * (1 + TIE)))
                cells = ", ".join(
                    f"(Λ = {sweep.lambda_factors[i]:g} Λ0, K = {sweep.k_factors[j]:g} K0)" for i, j in where
                )
                out.append(
                    Finding(f"Gain sweep: {names[1]} has a higher {label} than {names[0]} at {cells}.", "not-better")
                )
            out.append(
                Finding(
                    f"Gain sweep: {names[1]} has a lower {label} than {names[0]} at {lower} of {n} gain pairs, "
                    f"a higher one at {higher}, and about the same (within {TIE * 100:g} %) at {same}.",
                    kind,
                )
            )
    if np.isfinite(sweep.eq43_bound):
        low_cols = [j for j, f in enumerate(sweep.k_factors) if f * sweep.k0_min_eig <= sweep.eq43_bound]
        high_cols = [j for j in range(len(sweep.k_factors)) if j not in low_cols]
        if low_cols and high_cols:
            a = float(np.nanmedian(rmse[:, :, low_cols]))
            b = float(np.nanmedian(rmse[:, :, high_cols]))
            out.append(
                Finding(
                    f"Gain sweep: where λ_min(K) ≤ Δ_max ≈ {sweep.eq43_bound:.3g}, the bound estimated before "
                    f"the run (eq. 43 violated by that estimate; K/K0 ≤ "
                    f"{max(sweep.k_factors[j] for j in low_cols):g}) the median RMSE is {fmt('rmse', a)}, "
                    f"against {fmt('rmse', b)} where the estimate satisfies eq. (43): the "
                    f"{'larger' if a > b else 'smaller'} errors "
                    f"are on the side that the condition {'predicts' if a > b else 'does not predict'}."
                )
            )
    return out


def alpha_sweep_findings(sweep) -> list[Finding]:
    out = []
    for cond, label in sweep.conditions:
        for key in ("rmse", "chattering"):
            y = sweep.metric(key, cond)
            if not np.isfinite(y).any():
                out.append(Finding(f"Order sweep, {label}: no run completed.", "warning"))
                break
            k = int(np.nanargmin(y))
            name = LOWER_IS_BETTER[key][0]
            text = f"Order sweep, {label}: the lowest {name} is {fmt(key, y[k])} at α = {sweep.alphas[k]:g}"
            if 1.0 in sweep.alphas:
                one = float(y[sweep.alphas.index(1.0)])
                v = verdict(one, float(y[k]))
                text += f"; α = 1 gives {fmt(key, one)}" + (" (about the same)." if v == "about the same" else ".")
                kind = "better" if sweep.alphas[k] < 1.0 and v == "lower" else "not-better"
            else:
                text += "."
                kind = "neutral"
            out.append(Finding(text, kind))
        bad = [a for a, s in zip(sweep.alphas, sweep.statuses(cond), strict=True) if s != "completed"]
        if bad:
            out.append(
                Finding(
                    f"Order sweep, {label}: runs at α = {', '.join(f'{a:g}' for a in bad)} did not complete.", "warning"
                )
            )
    return out
