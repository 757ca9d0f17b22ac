"""Save the closed loop's results as they are today, so a refactor can be checked against them.

``python tests/baseline/make_baseline.py`` runs every experiment preset (``cdprlab experiments``)
at full length, plus short variants that reach the controllers, Caputo methods, allocation
methods and sensing options the presets do not use, and writes one compressed ``.npz`` per
run into this folder: the time series (t, X, Xdot, Xd, Xd_dot, u, tension, s, disturbance,
internal_force), the counters, the accumulators and the metrics. Full-length presets keep
every 10th recorded sample, the 2 s variants every 5th (the whole set stays ~2 MB).
The files were written from commit 92505f9 (before the component core), except those of
LATER_BASELINE: presets on parts 92505f9 did not have, written from the code that introduced
them (``python tests/baseline/make_baseline.py NAME ...`` writes only the named cases).
tests/test_baseline.py compares the current code with them all.

A few cases amplify rounding: a change of the arithmetic that moves no result beyond rounding (an exact
algebraic rewrite) still moves them past the test's 1e-9, because the same happens to them when one constant
of the old code moves by one unit in the last place. ``python tests/baseline/make_baseline.py --ulp NAME ...``
shows it: it runs the named cases with fast-L1's constant c_prev one ulp larger and prints each series' largest
relative difference to its file, the measure the test uses (``--drift NAME ...``: the same without the
perturbation, the current code against the file). Such cases are re-saved after a rewrite only when the
rewrite is shown to be exact by tests of its own, and :data:`RESAVED` says when, why, and what both
measures read on the code before.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SERIES = ("t", "X", "Xdot", "Xd", "Xd_dot", "u", "tension", "s", "disturbance", "internal_force")
PRESET_EVERY = 10  # keep every 10th sample of the full-length presets
VARIANT_EVERY = 5  # and every 5th of the short variants (the whole set stays ~2 MB)
SHORT = {"simulation.duration": 2.0}

# name -> (preset, overrides, keep every n-th sample)
VARIANTS: dict[str, tuple[str, dict, int]] = {
    "case2-pid": ("paper-case2", {**SHORT, "controller.type": "pid"}, VARIANT_EVERY),
    "case2-pid-gravity": (
        "paper-case2",
        {**SHORT, "controller.type": "pid", "controller.gravity": True},
        VARIANT_EVERY,
    ),
    "case2-computed-torque": ("paper-case2", {**SHORT, "controller.type": "computed-torque"}, VARIANT_EVERY),
    "case2-super-twisting": ("paper-case2", {**SHORT, "controller.type": "super-twisting"}, VARIANT_EVERY),
    "case2-none-diverges": ("paper-case2", {"simulation.duration": 1.0, "controller.type": "none"}, VARIANT_EVERY),
    "case2-l1": ("paper-case2", {**SHORT, "controller.fractional_method": "l1"}, VARIANT_EVERY),
    "case2-gl": ("paper-case2", {**SHORT, "controller.fractional_method": "gl"}, VARIANT_EVERY),
    "case2-gl-short": ("paper-case2", {**SHORT, "controller.fractional_method": "gl-short"}, VARIANT_EVERY),
    "case2-oustaloup": ("paper-case2", {**SHORT, "controller.fractional_method": "oustaloup"}, VARIANT_EVERY),
    "case2-sat-full-jacobian": (
        "paper-case2",
        {**SHORT, "controller.switching": "sat", "controller.jacobian": "full"},
        VARIANT_EVERY,
    ),
    "case2-tanh-centered": (
        "paper-case2",
        {**SHORT, "controller.switching": "tanh", "allocation.method": "centered"},
        VARIANT_EVERY,
    ),
    "case2-closed-form-hold": (
        "paper-case2",
        {**SHORT, "allocation.method": "closed-form", "allocation.fallback": "hold"},
        VARIANT_EVERY,
    ),
    "case2-sensing": (
        "paper-case2",
        {
            **SHORT,
            "simulation.position_noise": 1e-4,
            "simulation.angle_noise": 1e-4,
            "simulation.velocity_noise": 1e-3,
            "simulation.position_quantization": 1e-5,
            "simulation.computation_delay": True,
            "simulation.plant_substeps": 3,
            "simulation.record_every": 2,
        },
        VARIANT_EVERY,
    ),
    "case2-friction-random": (
        "paper-case2",
        {
            **SHORT,
            "robot.motor_coulomb": 2e-4,
            "robot.platform_viscous": [1.0, 1.0, 0.1],
            "robot.platform_coulomb": [0.5, 0.5, 0.01],
            "disturbance.type": "sinusoid+step+random",
            "disturbance.random_std": [1.0, 1.0, 0.02],
        },
        VARIANT_EVERY,
    ),
    "case2-quintic-substeps": (
        "paper-case2",
        {
            **SHORT,
            "trajectory.type": "quintic",
            "trajectory.start": [0.2, 0.0, 0.0],
            "trajectory.goal": [0.1, 0.1, 0.05],
            "trajectory.start_time": 0.2,
            "trajectory.duration": 1.0,
            "simulation.plant_substeps": 10,
        },
        VARIANT_EVERY,
    ),
    "planar8-centered": ("planar8-fosmc", {**SHORT, "allocation.method": "centered"}, VARIANT_EVERY),
    "planar8-closed-form-pid": (
        "planar8-fosmc",
        {**SHORT, "allocation.method": "closed-form", "controller.type": "pid"},
        VARIANT_EVERY,
    ),
    "planar8-infeasible-closest": ("planar8-fosmc", {**SHORT, "robot.tension_max": 25.0}, VARIANT_EVERY),
    "planar8-infeasible-hold": (
        "planar8-fosmc",
        {**SHORT, "robot.tension_max": 25.0, "allocation.fallback": "hold", "simulation.check_workspace": False},
        VARIANT_EVERY,
    ),
    "case2-stop-on-slack": (
        "paper-case2",
        {**SHORT, "controller.type": "none", "simulation.stop_on_slack": True},
        VARIANT_EVERY,
    ),
    "case2-saturation": ("paper-case2", {**SHORT, "robot.motor_torque_limit": 0.05}, VARIANT_EVERY),
    "case2-infeasible": (
        "paper-case2",
        {**SHORT, "robot.tension_max": 25.0, "simulation.check_workspace": False},
        VARIANT_EVERY,
    ),
    "case2-infeasible-stop": (
        "paper-case2",
        {**SHORT, "robot.tension_max": 25.0, "allocation.fallback": "stop", "simulation.check_workspace": False},
        VARIANT_EVERY,
    ),
}


# presets on parts the code of 92505f9 did not have ([sensing] encoders, [drives], [cables] real-cable
# true plants): saved from the merge that introduced them (2026-12-16), so later changes are checked
# too; tests/test_reference_loop.py covers the rest of the encoder presets with those sections ideal
LATER_BASELINE = {
    "paper-case2-encoders", "ipanema3-helix-encoders", "ipanema3-elastic", "cogiro-sag", "ipanema3-pulleys",
}  # fmt: skip
LATER_BASELINE |= {"cogiro-sag-joint", "cogiro-sag-compensated"}  # joint-space control (cdprlab.control.joint)


def cases() -> dict[str, tuple[str, dict, int]]:
    """Every preset at full length, then the variants."""
    from cdprlab.experiment import preset_names

    out: dict[str, tuple[str, dict, int]] = {name: (name, {}, PRESET_EVERY) for name in preset_names()}
    out.update(VARIANTS)
    return out


def run_case(preset: str, overrides: dict, every: int) -> dict[str, np.ndarray]:
    """The arrays saved for one run (series thinned to every ``every``-th sample)."""
    from cdprlab.experiment import load_experiment
    from cdprlab.simulation import simulate

    result = simulate(load_experiment(preset, overrides))
    data = {k: np.asarray(getattr(result, k))[::every] for k in SERIES}
    metrics = result.metrics()
    data["metric_names"] = np.array(list(metrics))
    data["metric_values"] = np.array([metrics[k] for k in metrics], float)
    data["counter_names"] = np.array(list(result.counters))
    data["counter_values"] = np.array(list(result.counters.values()), np.int64)
    data["acc_names"] = np.array(list(result.accumulators))
    data["acc_values"] = np.array(list(result.accumulators.values()), float)
    data["status"] = np.array(result.status)
    data["events"] = np.array(json.dumps(result.events))
    data["every"] = np.array(every)
    return data


# case -> when it was re-saved, the exact rewrite that moved it, and the two measures of the module docstring on
# the code before the rewrite (its drift against the old file / its drift under a 1-ulp perturbation of c_prev)
RESAVED: dict[str, str] = {
    "lemniscate-fosmc": (
        "2026-12-17, after fast-L1's exact W = V - B y rewrite and the rotation vector's series (main 106a0ad,"
        " 5555331): the new code read s 5.87e-9 against the old file (Xdot 1.8e-11, X 4.5e-13, every metric within"
        " 5.3e-13); the code before read 2.4e-16 / s 3.13e-9"
    ),
    "ipanema3-helix-encoders": (
        "2026-12-17, after the same rewrites and the pivot-free warm vertex (merge 84daa56): quantised encoder"
        " counts turn any rounding change into a different count somewhere, so the new code read s 0.74, Xdot 0.73,"
        " u 0.066, X 0.054 against the old file (the same counters; metrics within 0.4 %, hf_share 0.0305 ->"
        " 0.0306); the code before read 0 (identical) / s 0.89, Xdot 0.88, u 0.075"
    ),
}


def relative(a: np.ndarray, b: np.ndarray, floor: float = 1e-6) -> np.ndarray:
    """Per channel, max_k |a_k - b_k| / max(max_k |b_k|, floor): the series measure of tests/test_baseline.py."""
    a2 = a.reshape(a.shape[0], -1)
    b2 = b.reshape(b.shape[0], -1)
    if a2.shape[0] == 0:
        return np.zeros(a2.shape[1])
    scale = np.maximum(np.abs(b2).max(axis=0), floor)
    return np.abs(a2 - b2).max(axis=0) / scale


def drift(name: str, ulp: bool) -> dict[str, float]:
    """{series: largest relative difference} of case ``name`` against its file, with fast-L1's c_prev one ulp
    larger when ``ulp``; "counters" is how many counters differ."""
    import cdprlab.fractional.fast_l1 as fast_l1

    preset, overrides, every = cases()[name]
    exact = fast_l1._coefficients
    if ulp:

        def perturbed(alpha, dt, horizon, tol):
            c_loc, c_prev, decay, a, b = exact(alpha, dt, horizon, tol)
            return c_loc, c_prev * (1.0 + 2.0**-52), decay, a, b

        fast_l1._coefficients = perturbed
        fast_l1.fast_l1_coefficients.cache_clear()
    try:
        now = run_case(preset, overrides, every)
    finally:
        fast_l1._coefficients = exact
        fast_l1.fast_l1_coefficients.cache_clear()
    saved = np.load(HERE / f"{name}.npz")
    out = {k: float(relative(now[k], saved[k]).max()) for k in SERIES if now[k].shape == saved[k].shape}
    k = len(saved["counter_names"])
    out["counters"] = float(np.count_nonzero(now["counter_values"][:k] != saved["counter_values"]))
    return out


def main(names: list[str]) -> int:
    """Write the named cases (all when none is named); ``--drift`` / ``--ulp`` print the measures instead."""
    if names and names[0] in ("--drift", "--ulp"):
        for name in names[1:]:
            measures = drift(name, names[0] == "--ulp")
            top = sorted(measures.items(), key=lambda kv: -kv[1])
            print(name, " ".join(f"{k}={v:.3g}" for k, v in top if v > 0.0) or "identical")
        return 0
    chosen = {k: v for k, v in cases().items() if not names or k in names}
    unknown = set(names) - set(chosen)
    if unknown:
        print(f"unknown cases: {sorted(unknown)}", file=sys.stderr)
        return 2
    for name, (preset, overrides, every) in chosen.items():
        data = run_case(preset, overrides, every)
        np.savez_compressed(HERE / f"{name}.npz", **data)
        print(f"{name}: {data['status']}, {data['t'].shape[0]} samples", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
