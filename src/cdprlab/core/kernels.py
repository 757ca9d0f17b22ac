"""The loop's own compiled bookkeeping, shared by every combination of components.

Events and counters, the cable tension check of every plant step, the drives (computation
delay and torque saturation), the measurement of the true state, the metric sums over every
control sample and the recorder. Every kernel works on arrays its caller built and compiles
without numba's runtime (:data:`cdprlab.jit.NO_RUNTIME`), so the control step does no
reference counting.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cdprlab.jit import NO_RUNTIME

JIT = {"cache": True, "error_model": "numpy", **NO_RUNTIME}
#: for the thin steps the loop calls (unpack a tuple, call the math): inlined into the loop, which saves
#: passing their tuples of arrays (~7 machine words per array) through a call. The math they call is
#: plain JIT, compiled once per process and shared by every generated loop: numba re-types and
#: re-optimises an inlined body in every loop it reaches (docs/performance.md, compile).
JIT_INLINE = {**JIT, "inline": "always"}

# event kinds
SLACK, OVER_TENSION, INFEASIBLE, SATURATION, DIVERGED, STOPPED, FK_FAILED, RATE_LIMITED = 1, 2, 3, 4, 5, 6, 7, 8
EVENT_NAMES = {
    SLACK: "slack",
    OVER_TENSION: "over-tension",
    INFEASIBLE: "infeasible-allocation",
    SATURATION: "torque-saturation",
    DIVERGED: "diverged",
    STOPPED: "stopped",
    FK_FAILED: "fk-failed",  # the sensor's forward kinematics did not converge (index: status, value: residual)
    RATE_LIMITED: "rate-limited",  # a drive (cdprlab.drives) at its torque-rate limit (value: the wanted rate)
}
# counters, in the order of COUNTER_NAMES
COUNTER_NAMES = (
    "events",
    "events_dropped",
    "slack_substeps",
    "over_tension_substeps",
    "infeasible_steps",
    "saturated_steps",
    "status",
    "steps",
    "slack_samples",
    "fk_failed_steps",
    "rate_limited_steps",
)
(
    C_EVENTS,
    C_DROPPED,
    C_SLACK_STEPS,
    C_OVER_STEPS,
    C_INFEASIBLE,
    C_SATURATED,
    C_STATUS,
    C_STEPS,
    C_SLACK_SAMPLES,
    C_FK_FAILED,
    C_RATE_LIMITED,
) = range(len(COUNTER_NAMES))
NCOUNT = len(COUNTER_NAMES)
# run status
COMPLETED, STATUS_DIVERGED, STOPPED_SLACK, STOPPED_INFEASIBLE = range(4)
STATUS_NAMES = {
    COMPLETED: "completed",
    STATUS_DIVERGED: "diverged",
    STOPPED_SLACK: "stopped on slack",
    STOPPED_INFEASIBLE: "stopped: infeasible allocation",
}
DIVERGENCE_REASONS = {
    1: "non-finite state",
    2: "platform left the frame",
    # M_eq = r M + (I_m / r) J^T J is positive definite for any J, so in practice this catches a
    # NaN in the model; a rank-deficient J(X) is not detected here (the frame check is the guard)
    3: "non-finite or singular M_eq (det M_eq not > 0)",
    4: "a cable model's solver failed (catenary Newton: no solution or not converged)",
}
# metric sums over every control sample: the scalars, then one sum of e_c^2 per pose-error
# channel c (n of them), then the sample count; names in cdprlab.metrics.accumulator_names
A_ISE, A_IAE, A_ITAE, A_EFFORT, A_TV, A_MAXERR, A_TMIN, A_TMAX = range(8)
A_CHANNELS = 8


@njit(**JIT)
def event(events, counters, t, kind, index, value):
    """Append one event (t, kind, index, value), or count it as dropped when the table is full."""
    n = int(counters[C_EVENTS])
    if n < events.shape[0]:
        events[n, 0] = t
        events[n, 1] = kind
        events[n, 2] = index
        events[n, 3] = value
        counters[C_EVENTS] = n + 1
    else:
        counters[C_DROPPED] += 1


@njit(**JIT_INLINE)
def check_tensions(tau, monitor, ts, events, counters):
    """Slack (< t_min) and over-tension (> t_max) of every cable at a plant step; returns any slack.

    ``monitor`` = (bounds [t_min, t_max, stop_on_slack], slack (m,) bool, over (m,) bool,
    flagged (1,) bool). An event is recorded when a cable enters a state, not at every step.
    """
    bounds, slack, over, flagged = monitor
    tmin = bounds[0]
    tmax = bounds[1]
    m = tau.shape[0]
    any_slack = False
    any_over = False
    tau_lo = tau[0]
    tau_hi = tau[0]
    for i in range(1, m):
        tau_lo = min(tau_lo, tau[i])
        tau_hi = max(tau_hi, tau[i])
    if tau_lo < tmin or tau_hi > tmax or flagged[0]:  # per-cable bookkeeping only when needed
        flagged[0] = False
        for i in range(m):
            if tau[i] < tmin:
                any_slack = True
                if not slack[i]:
                    event(events, counters, ts, SLACK, i, tau[i])
                slack[i] = True
            else:
                slack[i] = False
            if tau[i] > tmax:
                any_over = True
                if not over[i]:
                    event(events, counters, ts, OVER_TENSION, i, tau[i])
                over[i] = True
            else:
                over[i] = False
        flagged[0] = any_slack or any_over
    if any_slack:
        counters[C_SLACK_STEPS] += 1
    if any_over:
        counters[C_OVER_STEPS] += 1
    return any_slack


@njit(**JIT_INLINE)
def drive(drives, k, t, u, u_apply, events, counters):
    """The torques the drives apply: u_(k-1) with the computation delay, limited to |u| <= u_max.

    ``drives`` = (options [delay, saturate, u_max], u_prev (m,), saturated (m,) bool).
    """
    options, u_prev, saturated = drives
    m = u.shape[0]
    if options[0] > 0.0:  # u_(k-1); during the first period the drives hold u_0
        for i in range(m):
            u_apply[i] = u_prev[i] if k > 0 else u[i]
            u_prev[i] = u[i]
    else:
        for i in range(m):
            u_apply[i] = u[i]
    if options[1] > 0.0:
        umax = options[2]
        any_sat = False
        for i in range(m):
            if abs(u_apply[i]) > umax:
                if not saturated[i]:
                    event(events, counters, t, SATURATION, i, u_apply[i])
                saturated[i] = True
                any_sat = True
                u_apply[i] = umax if u_apply[i] > 0 else -umax
            else:
                saturated[i] = False
        if any_sat:
            counters[C_SATURATED] += 1


@njit(**JIT)
def sensor_init(sensor):
    """Seed the measurement noise of the run."""
    np.random.seed(int(sensor[2][1]))  # noqa: NPY002 (numba has no Generator in compiled code)
    sensor[2][2] = 0.0  # the sample counter of the history


@njit(**JIT)
def sense(y, sensor, t, Xm, Xdm, events, counters):
    """What the controller measures: the true pose and twist, plus Gaussian noise and quantisation.

    ``sensor`` = (pose noise std per pose channel, twist noise std per twist channel,
    [quantisation step, seed, sample counter], history of the measured pose, of the true pose,
    of the measured twist (samples, channels)); the pose is the first ``Xm.shape[0]`` entries of the state.
    """
    pose_std, twist_std, opts, hm, ht, hv = sensor
    npose = Xm.shape[0]
    for a in range(npose):
        Xm[a] = y[a]
    for a in range(Xdm.shape[0]):
        Xdm[a] = y[npose + a]
    for a in range(npose):
        if pose_std[a] > 0.0:
            Xm[a] += pose_std[a] * np.random.standard_normal()  # noqa: NPY002
    for a in range(Xdm.shape[0]):
        if twist_std[a] > 0.0:
            Xdm[a] += twist_std[a] * np.random.standard_normal()  # noqa: NPY002
    q = opts[0]
    if q > 0.0:
        for a in range(npose):
            Xm[a] = np.round(Xm[a] / q) * q
    k = int(opts[2])
    if k < hm.shape[0]:  # every sample, for the estimation error metrics
        for a in range(npose):
            hm[k, a] = Xm[a]
            ht[k, a] = y[a]
        for a in range(Xdm.shape[0]):
            hv[k, a] = Xdm[a]
    opts[2] = k + 1.0


@njit(**JIT_INLINE)
def accumulate(acc, t, dt, k, err, npos, u_apply, u_last, tau):
    """Add one control sample to the metric sums (true pose error ``err``, its first ``npos``
    channels the position, applied torques, cable tensions)."""
    n = err.shape[0]
    rho2 = 0.0
    for c in range(npos):
        rho2 += err[c] * err[c]
    rho = np.sqrt(rho2)
    acc[A_ISE] += rho2 * dt
    acc[A_IAE] += rho * dt
    acc[A_ITAE] += t * rho * dt
    for c in range(n):
        acc[A_CHANNELS + c] += err[c] * err[c]
    acc[A_CHANNELS + n] += 1.0
    if rho > acc[A_MAXERR]:
        acc[A_MAXERR] = rho
    un = 0.0
    tv = 0.0
    for i in range(u_apply.shape[0]):
        un += u_apply[i] * u_apply[i]
        tv += abs(u_apply[i] - u_last[i])
        u_last[i] = u_apply[i]
        if tau[i] < acc[A_TMIN]:
            acc[A_TMIN] = tau[i]
        if tau[i] > acc[A_TMAX]:
            acc[A_TMAX] = tau[i]
    acc[A_EFFORT] += un * dt
    if k > 0:
        acc[A_TV] += tv


@njit(**JIT_INLINE)
def record(rec, n_rec, t, y, ref, s, w, u, tau, lam):
    """Write recorded sample ``n_rec``: the pose and twist from the state, X_d and X_d', s, the
    disturbance, u, the tensions and the allocation's internal force; returns the new count."""
    rt, rX, rXd, rref, ru, rtau, rs, rw, rlam = rec
    if n_rec >= rt.shape[0]:
        return n_rec
    rt[n_rec] = t
    npose = rX.shape[1]
    for a in range(npose):
        rX[n_rec, a] = y[a]
    for a in range(rXd.shape[1]):
        rXd[n_rec, a] = y[npose + a]
        rs[n_rec, a] = s[a]
        rw[n_rec, a] = w[a]
    for c in range(rref.shape[1]):
        rref[n_rec, c] = ref[c]
    for i in range(ru.shape[1]):
        ru[n_rec, i] = u[i]
        rtau[n_rec, i] = tau[i]
    rlam[n_rec] = lam
    return n_rec + 1
