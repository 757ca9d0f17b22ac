"""Compiled controller steps and the one dispatcher the simulator calls."""

from __future__ import annotations

import numpy as np
from numba import njit

from cdprlab.control.base import CTC, FOSMC, HOLD, NONE, PID, SAT, SIGN, STA
from cdprlab.fractional import caputo_step
from cdprlab.jit import NO_RUNTIME


@njit(cache=True, error_model="numpy", inline="always")
def _switch(kind, x, width):
    if kind == SIGN:
        if x > 0.0:
            return 1.0
        if x < 0.0:
            return -1.0
        return 0.0
    if kind == SAT:
        y = x / width
        if y > 1.0:
            return 1.0
        if y < -1.0:
            return -1.0
        return y
    return np.tanh(x / width)


@njit(cache=True, error_model="numpy", inline="always")
def _sgn(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _mat3_vec(P, offset, x, out):
    for a in range(3):
        out[a] = P[offset + 3 * a] * x[0] + P[offset + 3 * a + 1] * x[1] + P[offset + 3 * a + 2] * x[2]


@njit(cache=True, error_model="numpy", inline="always")
def _model_output(Meq, heq, acc, v):
    for a in range(3):
        v[a] = Meq[a, 0] * acc[0] + Meq[a, 1] * acc[1] + Meq[a, 2] * acc[2] + heq[a]


# Without numba's runtime (cdprlab.jit.NO_RUNTIME): inlined, or with the runtime, it paid ~20
# atomic increfs and as many decrefs per step on its 20 array arguments.
@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def controller_step(
    code,
    params,
    state,
    op1_code,
    op1_params,
    op1_state,
    op2_code,
    op2_params,
    op2_state,
    dt,
    e,
    edot,
    xdd_d,
    Meq,
    heq,
    radius,
    gravity_wrench,
    out,
    s,
    w1,
    w2,
    w3,
):
    """One controller sample. ``out`` gets v (3 values) or, for constant controllers, u (m values).

    e = X_d - X and edot = X_d' - Xdot are the measured errors at this sample; Meq, heq
    the nominal equivalent model at the measured state. ``s`` receives the sliding
    variable (zeros for controllers without one); w1..w3 are 3-vectors of scratch.
    """
    if code == NONE or code == HOLD:
        for i in range(params.shape[0]):
            out[i] = params[i]
        for a in range(3):
            s[a] = 0.0
        return
    if code == FOSMC:
        # s = D^alpha e + Lambda e ; acc = Xdd_d + D^(1-alpha)(Lambda e_dot) + K sw(s)
        caputo_step(op1_code, op1_params, op1_state, e, w1)
        _mat3_vec(params, 3, e, w2)
        for a in range(3):
            s[a] = w1[a] + w2[a]
        _mat3_vec(params, 3, edot, w2)
        caputo_step(op2_code, op2_params, op2_state, w2, w1)
        kind = int(params[1])
        width = params[2]
        for a in range(3):
            w3[a] = _switch(kind, s[a], width)
        _mat3_vec(params, 12, w3, w2)
        for a in range(3):
            w3[a] = xdd_d[a] + w1[a] + w2[a]
        _model_output(Meq, heq, w3, out)
        return
    if code == PID:
        # F = Kp e + Ki int e + Kd e_dot (+ gravity feed-forward); v = r F
        for a in range(3):
            state[a] += e[a] * dt
        _mat3_vec(params, 1, e, w1)
        _mat3_vec(params, 10, state, w2)
        _mat3_vec(params, 19, edot, w3)
        g = params[0]
        for a in range(3):
            out[a] = radius * (w1[a] + w2[a] + w3[a] - g * gravity_wrench[a])
            s[a] = 0.0
        return
    if code == CTC:
        _mat3_vec(params, 0, e, w1)
        _mat3_vec(params, 9, edot, w2)
        for a in range(3):
            w3[a] = xdd_d[a] + w1[a] + w2[a]
            s[a] = 0.0
        _model_output(Meq, heq, w3, out)
        return
    if code == STA:
        _mat3_vec(params, 0, e, w1)
        _mat3_vec(params, 0, edot, w2)
        for a in range(3):
            s[a] = edot[a] + w1[a]
        for a in range(3):
            sg = _sgn(s[a])
            w3[a] = xdd_d[a] + w2[a] + params[9 + a] * np.sqrt(abs(s[a])) * sg + state[a]
            state[a] += params[12 + a] * sg * dt
        _model_output(Meq, heq, w3, out)
        return
