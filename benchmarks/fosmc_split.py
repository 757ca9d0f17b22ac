"""Where the FO-SMC control step of ``ipanema3-helix`` (6 channels) spends its time, part by part.

The pose errors of a recorded run of the preset are replayed through compiled drivers that do one part of the
controller's step per sample: the whole step (the ``control`` role, as ``benchmarks.spatial_roles`` times it),
its two Caputo operators through the dispatcher (``caputo_step``, one call each, or ``caputo_step2``, one call for
both), the same two ``fast_l1_step`` bodies inlined into the driver (no dispatcher call), and the rest of the step
without the operators (the gain products, the switching function, ``model_output``). CPU time of this thread,
minimum over the rounds, ns per control step. The parts overlap in the processor, so they need not add up.

Run: ``python -m benchmarks.fosmc_split [--rounds N]``. Not part of ``python -m benchmarks`` (a diagnosis of one
role; ``benchmarks.spatial_roles`` is the per-role table).
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np
from numba import njit

from benchmarks.spatial_roles import _front, _step, recorded_run
from cdprlab.control.base import gain_times, matvec, model_output
from cdprlab.control.switching import switch
from cdprlab.core.component import M_HEQ, M_MEQ
from cdprlab.fractional import caputo_step
from cdprlab.fractional.fast_l1 import fast_l1_step
from cdprlab.fractional.methods import caputo_step2


@njit(cache=False)
def _whole(control, ctrl, model, dt, E, Ed, Xdd, V, s):
    for k in range(E.shape[0]):
        control(ctrl, model, dt, E[k], Ed[k], Xdd[k], V[k], s)


@njit(cache=False)
def _dispatch(p1, s1, p2, s2, E, F, w1, w2):
    for k in range(E.shape[0]):
        caputo_step(int(p1[0]), p1, s1, E[k], w1)
        caputo_step(int(p2[0]), p2, s2, F[k], w2)


@njit(cache=False)
def _dispatch2(p1, s1, p2, s2, E, F, w1, w2):
    for k in range(E.shape[0]):
        caputo_step2(int(p1[0]), p1, s1, E[k], w1, int(p2[0]), p2, s2, F[k], w2)


@njit(cache=False)
def _inlined(p1, s1, p2, s2, E, F, w1, w2):
    nch = int(p1[3])
    for k in range(E.shape[0]):
        n = s1[0]
        fast_l1_step(p1, s1, E[k], w1, nch, int(n))
        s1[0] = n + 1.0
        n = s2[0]
        fast_l1_step(p2, s2, F[k], w2, nch, int(n))
        s2[0] = n + 1.0


@njit(cache=False)
def _rest(Lam, K, dl, dk, kind, width, model, E, Ed, Xdd, D1, D2, V, s, w2, w3):
    """The FO-SMC step without its two operators (their outputs D1, D2 precomputed); dl, dk the diagonal flags
    (0.0: the full 6x6 row sums, as before the flags)."""
    n = E.shape[1]
    for k in range(E.shape[0]):
        gain_times(Lam, dl, Ed[k], w2)
        gain_times(Lam, dl, E[k], w2)
        for a in range(n):
            s[a] = D1[k, a] + w2[a]
        for a in range(n):
            w3[a] = switch(kind, s[a], width)
        gain_times(K, dk, w3, w2)
        for a in range(n):
            w3[a] = Xdd[k, a] + D2[k, a] + w2[a]
        model_output(model[M_MEQ], model[M_HEQ], w3, V[k])


@njit(cache=False)
def _matvecs(Lam, K, E, Ed, w2):
    for k in range(E.shape[0]):
        matvec(Lam, E[k], w2)
        matvec(Lam, Ed[k], w2)
        matvec(K, E[k], w2)


@njit(cache=False)
def _output(model, Xdd, V):
    for k in range(Xdd.shape[0]):
        model_output(model[M_MEQ], model[M_HEQ], Xdd[k], V[k])


def split(rounds: int = 15) -> dict[str, float]:
    """{part: ns per control step (min over rounds)} on the recorded errors of ipanema3-helix."""
    exp, res, c, steps = recorded_run()
    ctrl, model = c["controller"].data, c["nominal"].data
    scalars, Lam, K = ctrl[0], ctrl[1], ctrl[2]
    op1, op2 = c["controller"].info["operators"]
    control = _step(steps["control"])
    T, X, Xd = (np.ascontiguousarray(a) for a in (res.t, res.X, res.Xdot))
    N, n = Xd.shape
    E, Ed, Xdd, V = np.empty((N, n)), np.empty((N, n)), np.empty((N, n)), np.empty((N, n))
    rf = np.empty(X.shape[1] + 2 * n)
    # the measured errors of the run, as the loop computes them (reference + pose_error on the recorded states)
    _front(_step(steps["reference"]), _step(steps["pose_error"]), c["reference"].data, T, X, Xd, rf, E, Ed, Xdd)
    F = np.ascontiguousarray(Ed @ Lam.T)
    s = np.zeros(n)
    w1, w2, w3 = np.zeros(n), np.zeros(n), np.zeros(n)
    D1, D2 = np.zeros((N, n)), np.zeros((N, n))
    st1, st2 = op1.fresh_state(), op2.fresh_state()
    for k in range(N):
        caputo_step(op1.code, op1.params, st1, E[k], D1[k])
        caputo_step(op2.code, op2.params, st2, F[k], D2[k])
    kind, width, dl, dk = int(scalars[0]), float(scalars[1]), float(scalars[2]), float(scalars[3])
    dt = exp.simulation.dt
    p1, p2 = op1.params, op2.params
    # every driver keeps its own operator states (past the first sample; the horizon is 10^8 steps)
    sa, sb, sc = (st1.copy(), st2.copy()), (st1.copy(), st2.copy()), (st1.copy(), st2.copy())

    def timed(f: Any) -> float:
        t0 = time.thread_time()
        f()
        return time.thread_time() - t0

    parts: dict[str, Any] = {
        "whole control step": lambda: _whole(control, ctrl, model, dt, E, Ed, Xdd, V, s),
        "two caputo_step calls (dispatcher)": lambda: _dispatch(p1, sa[0], p2, sa[1], E, F, w1, w2),
        "one caputo_step2 call (dispatcher)": lambda: _dispatch2(p1, sb[0], p2, sb[1], E, F, w1, w2),
        "two fast_l1_step bodies inlined": lambda: _inlined(p1, sc[0], p2, sc[1], E, F, w1, w2),
        "rest, diagonal gains per channel": lambda: _rest(
            Lam, K, dl, dk, kind, width, model, E, Ed, Xdd, D1, D2, V, s, w2, w3
        ),
        "rest, gains as full 6x6 row sums": lambda: _rest(
            Lam, K, 0.0, 0.0, kind, width, model, E, Ed, Xdd, D1, D2, V, s, w2, w3
        ),
        "three 6x6 gain matvecs": lambda: _matvecs(Lam, K, E, Ed, w2),
        "model_output (6x6 M_eq)": lambda: _output(model, Xdd, V),
    }
    best = dict.fromkeys(parts, np.inf)
    for f in parts.values():
        f()  # compile
    for _ in range(rounds):
        for name, f in parts.items():
            best[name] = min(best[name], timed(f))
    return {k: v / N * 1e9 for k, v in best.items()}


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    rounds = int(args[args.index("--rounds") + 1]) if "--rounds" in args else 15
    for name, ns in split(rounds).items():
        print(f"{name:45s} {ns:8.1f} ns")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
