"""The closed loop: one compiled loop per run, and the Result it returns.

Timing (docs/conventions.md): the controller samples at t_k = k dt (dt = 1/control_rate).
At t_k it measures X and Xdot (plus noise and quantization when asked), evaluates the
reference X_d(t_k), computes u_k, and the drives apply u_k (or u_(k-1) with the
one-sample computation delay) as a zero-order hold on [t_k, t_(k+1)); the true plant is
integrated over that interval by ``plant_substeps`` RK4 steps with the disturbance
evaluated at each RK4 stage time. The recorded tension at t_k is eq. (13) at the state
of t_k under the applied u. Slack (tension < t_min), over-tension (> t_max), infeasible
allocation and torque saturation are checked at every RK4 step start or control step,
counted and recorded as events; nothing is clipped silently.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit, typeof

from cdprlab.control.base import model_jacobian
from cdprlab.control.kernels import controller_step
from cdprlab.disturbance import compile_disturbance, disturbance_wrench
from cdprlab.dynamics import (
    RADIUS,
    TORQUE_LIMIT,
    cable_tensions,
    equivalent_bias,
    equivalent_mass,
    plant_rhs,
    solve3,
)
from cdprlab.experiment import Experiment, start_pose
from cdprlab.kinematics import cable_geometry, jacobian_rate_kernel
from cdprlab.tension import (
    FALLBACKS,
    METHODS,
    allocate_redundant,
    choose_lambda,
    null_basis,
    null_vector_4,
    pseudo_inverse,
    pseudo_inverse_apply,
    tension_map,
)
from cdprlab.trajectory import compile_trajectory, reference

# event kinds
SLACK, OVER_TENSION, INFEASIBLE, SATURATION, DIVERGED, STOPPED = 1, 2, 3, 4, 5, 6
EVENT_NAMES = {
    SLACK: "slack",
    OVER_TENSION: "over-tension",
    INFEASIBLE: "infeasible-allocation",
    SATURATION: "torque-saturation",
    DIVERGED: "diverged",
    STOPPED: "stopped",
}
# counters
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
) = range(9)
NCOUNT = 9
STATUS_NAMES = {
    0: "completed",
    1: "diverged",
    2: "stopped on slack",
    3: "stopped: infeasible allocation",
}
DIVERGENCE_REASONS = {
    1: "non-finite state",
    2: "platform left the frame",
    # M_eq = r M + (I_m / r) J^T J is positive definite for any J, so in practice this catches a
    # NaN in the model; a rank-deficient J(X) is not detected here (the frame check is the guard)
    3: "non-finite or singular M_eq (det M_eq not > 0)",
}
# metric accumulators (true error, at every control sample)
A_ISE, A_IAE, A_ITAE, A_EFFORT, A_TV, A_MAXERR, A_TMIN, A_TMAX, A_SX, A_SY, A_SPHI, A_N = range(12)
NACC = 12
# sensing options
(
    S_POS,
    S_ANG,
    S_VEL,
    S_QUANT,
    S_DELAY,
    S_SATURATE,
    S_STOP_SLACK,
    S_SEED,
    S_XMIN,
    S_XMAX,
    S_YMIN,
    S_YMAX,
) = range(12)


@njit(cache=True, error_model="numpy")
def _event(events, counters, t, kind, index, value):
    n = int(counters[C_EVENTS])
    if n < events.shape[0]:
        events[n, 0] = t
        events[n, 1] = kind
        events[n, 2] = index
        events[n, 3] = value
        counters[C_EVENTS] = n + 1
    else:
        counters[C_DROPPED] += 1


@njit(cache=True, error_model="numpy")
def closed_loop(
    n_steps, dt, substeps, record_every,
    geom_t, dyn_t, geom_n, dyn_n, J0, constant_J,
    traj_code, traj_params, traj_table,
    d_sines, d_steps, d_table, d_dt,
    c_code, c_params, c_state, o1c, o1p, o1s, o2c, o2p, o2s, allocate,
    a_method, a_fallback, a_lo, a_hi,
    sensing, y0,
    rec_t, rec_X, rec_Xdot, rec_ref, rec_u, rec_tau, rec_s, rec_w, rec_lam,
    events, counters, acc,
):  # fmt: skip
    """Run the closed loop for n_steps control periods; returns the number of samples recorded."""
    m = geom_t.shape[0]
    # scratch, allocated once
    y = y0.copy()
    ytmp = np.empty(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    J = np.empty((m, 3))
    Jd = np.empty((m, 3))
    Meq = np.empty((3, 3))
    rhs = np.empty(3)
    # nominal-model scratch (the controller's own)
    Ln = np.empty(m)
    Un = np.empty((m, 2))
    armsn = np.empty((m, 2))
    Jn = np.empty((m, 3))
    Jdn = np.zeros((m, 3))
    Meqn = np.empty((3, 3))
    heqn = np.empty(3)
    hn = np.empty(3)
    qbn = np.empty(m)
    zero3 = np.zeros(3)
    Xm = np.empty(3)
    Xdm = np.empty(3)
    ref = np.empty(9)
    xdd_d = np.empty(3)
    vel = np.empty(3)
    accel = np.empty(3)
    Pn = np.empty((m, 3))
    e = np.empty(3)
    ed = np.empty(3)
    out = np.empty(max(3, m))
    s = np.zeros(3)
    w1 = np.empty(3)
    w2 = np.empty(3)
    w3 = np.empty(3)
    JtJ = np.empty((3, 3))
    u_p = np.empty(m)
    tau_p = np.empty(m)
    nvec = np.empty(m)
    dvec = np.empty(m)
    # m > 4 cables: null-space basis and the QP/LP scratch (tension.allocate_redundant)
    rr = max(m - 3, 1)
    Nb = np.zeros((m, rr))
    qr_h = np.empty((m, 3))
    qr_v = np.empty((m, 3))
    qr_b = np.empty(3)
    u_null = np.zeros(m)
    q_C = np.empty((2 * m, rr))
    q_b = np.empty(2 * m)
    q_w = np.empty(2 * m)
    q_y0 = np.empty(rr)
    q_y = np.empty(rr)
    q_keep = np.empty(rr)
    q_J = np.empty((rr, rr))
    q_R = np.empty((rr, rr))
    q_d = np.empty(rr)
    q_z = np.empty(rr)
    q_rv = np.empty(rr)
    q_u = np.empty(rr + 1)
    q_act = np.empty(rr, dtype=np.int64)
    q_T = np.empty((rr + 2, 2 * m + rr + 2))
    q_basis = np.empty(rr + 1, dtype=np.int64)
    xdd_hat = np.empty(3)
    vres = np.empty(3)
    u = np.zeros(m)
    u_prev = np.zeros(m)
    u_apply = np.zeros(m)
    u_last = np.zeros(m)
    tau = np.empty(m)
    wext = np.empty(3)
    gw = np.empty(3)
    slack = np.zeros(m, dtype=np.bool_)
    over = np.zeros(m, dtype=np.bool_)
    saturated = np.zeros(m, dtype=np.bool_)
    flagged = False  # some cable is marked slack or over-tensioned
    lam = 0.0
    r = dyn_n[RADIUS]
    umax = dyn_t[TORQUE_LIMIT]
    tmin = dyn_t[15]
    tmax = dyn_t[16]
    gw[0] = dyn_n[0] * dyn_n[2]
    gw[1] = dyn_n[0] * dyn_n[3]
    gw[2] = 0.0
    if constant_J:
        for i in range(m):
            for a in range(3):
                Jn[i, a] = J0[i, a]
        if m == 4:
            null_vector_4(Jn, nvec)
        else:
            null_basis(Jn, qr_h, qr_v, qr_b, Nb)
        equivalent_mass(Jn, dyn_n, Meqn)  # constant with a constant J
        pseudo_inverse(Jn, JtJ, w1, Pn)
        for i in range(m):
            dvec[i] = -nvec[i] / r
    np.random.seed(int(sensing[S_SEED]))
    hsub = dt / substeps
    n_rec = 0
    acc[A_TMIN] = np.inf
    acc[A_TMAX] = -np.inf
    status = 0
    w_time = np.nan  # the time wext was last evaluated at (RK4 stage 4 = next stage 1, often)
    for k in range(n_steps + 1):
        t = k * dt
        # ---- measurement at t_k ----
        for a in range(3):
            Xm[a] = y[a]
            Xdm[a] = y[3 + a]
        if sensing[S_POS] > 0.0:
            Xm[0] += sensing[S_POS] * np.random.standard_normal()
            Xm[1] += sensing[S_POS] * np.random.standard_normal()
        if sensing[S_ANG] > 0.0:
            Xm[2] += sensing[S_ANG] * np.random.standard_normal()
        if sensing[S_VEL] > 0.0:
            for a in range(3):
                Xdm[a] += sensing[S_VEL] * np.random.standard_normal()
        if sensing[S_QUANT] > 0.0:
            q = sensing[S_QUANT]
            for a in range(3):
                Xm[a] = np.round(Xm[a] / q) * q
        # ---- reference and errors ----
        reference(traj_code, traj_params, traj_table, t, ref)
        for a in range(3):
            e[a] = ref[a] - Xm[a]
            ed[a] = ref[3 + a] - Xdm[a]
            xdd_d[a] = ref[6 + a]
        # ---- nominal model at the measured state ----
        if not constant_J:
            cable_geometry(Xm, geom_n, Ln, Un, armsn, Jn)
            jacobian_rate_kernel(Xdm, Ln, Un, armsn, Jdn)
            if m == 4:
                null_vector_4(Jn, nvec)
            else:
                null_basis(Jn, qr_h, qr_v, qr_b, Nb)
            equivalent_mass(Jn, dyn_n, Meqn)
            for i in range(m):
                dvec[i] = -nvec[i] / r
        equivalent_bias(Xdm, Jn, Jdn, dyn_n, zero3, heqn, hn, qbn)
        # ---- controller ----
        controller_step(
            c_code, c_params, c_state, o1c, o1p, o1s, o2c, o2p, o2s, dt, e, ed, xdd_d,
            Meqn, heqn, r, gw, out, s, w1, w2, w3,
        )  # fmt: skip
        if allocate:
            if constant_J:  # u_p = (J^T)^+ v with the precomputed pseudo-inverse
                for i in range(m):
                    u_p[i] = Pn[i, 0] * out[0] + Pn[i, 1] * out[1] + Pn[i, 2] * out[2]
            else:
                pseudo_inverse_apply(Jn, out, JtJ, w1, u_p)
            for a in range(3):
                vres[a] = out[a] - heqn[a]
            solve3(Meqn, vres, xdd_hat)
            tension_map(Xdm, xdd_hat, Jn, Jdn, dyn_n, u_p, tau_p)
            if m == 4:
                lam_new, feasible = choose_lambda(tau_p, dvec, a_lo, a_hi, a_method, a_fallback, lam)
                value = lam_new
                lam = lam_new
                for i in range(m):
                    u[i] = u_p[i] + lam * nvec[i]
            else:  # u = u_p + N z, z from the QP (tension.allocate_redundant); lam records ||N z||
                feasible, value = allocate_redundant(
                    Nb, tau_p, a_lo, a_hi, r, a_method, a_fallback, u_null,
                    q_C, q_b, q_w, q_y0, q_y, q_keep, q_J, q_R, q_d, q_z, q_rv, q_u, q_act, q_T, q_basis,
                )  # fmt: skip
                lam = 0.0
                for i in range(m):
                    u[i] = u_p[i] + u_null[i]
                    lam += u_null[i] * u_null[i]
                lam = np.sqrt(lam)
            if not feasible:
                counters[C_INFEASIBLE] += 1
                _event(events, counters, t, INFEASIBLE, -1, value)
                if a_fallback == 2:
                    status = 3
        else:
            for i in range(m):
                u[i] = out[i]
        if sensing[S_DELAY] > 0.0:  # u_(k-1); during the first period the drives hold u_0
            for i in range(m):
                u_apply[i] = u_prev[i] if k > 0 else u[i]
                u_prev[i] = u[i]
        else:
            for i in range(m):
                u_apply[i] = u[i]
        if sensing[S_SATURATE] > 0.0:
            any_sat = False
            for i in range(m):
                if abs(u_apply[i]) > umax:
                    if not saturated[i]:
                        _event(events, counters, t, SATURATION, i, u_apply[i])
                    saturated[i] = True
                    any_sat = True
                    u_apply[i] = umax if u_apply[i] > 0 else -umax
                else:
                    saturated[i] = False
            if any_sat:
                counters[C_SATURATED] += 1
        # ---- plant over [t_k, t_k+1) with sub-steps; tensions at each sub-step start ----
        record = k % record_every == 0
        t_stop = t
        for j in range(substeps):
            ts = t + j * hsub
            if ts != w_time:
                disturbance_wrench(ts, d_sines, d_steps, d_table, d_dt, wext)
                w_time = ts
            det = plant_rhs(y, u_apply, wext, geom_t, dyn_t, k1, J, Jd, Meq, rhs)
            for a in range(3):
                vel[a] = y[3 + a]
                accel[a] = k1[3 + a]
            cable_tensions(vel, accel, u_apply, J, Jd, dyn_t, tau)
            any_slack = False
            any_over = False
            tau_lo = tau[0]
            tau_hi = tau[0]
            for i in range(1, m):
                tau_lo = min(tau_lo, tau[i])
                tau_hi = max(tau_hi, tau[i])
            if tau_lo < tmin or tau_hi > tmax or flagged:  # per-cable bookkeeping only when needed
                flagged = False
                for i in range(m):
                    if tau[i] < tmin:
                        any_slack = True
                        if not slack[i]:
                            _event(events, counters, ts, SLACK, i, tau[i])
                        slack[i] = True
                    else:
                        slack[i] = False
                    if tau[i] > tmax:
                        any_over = True
                        if not over[i]:
                            _event(events, counters, ts, OVER_TENSION, i, tau[i])
                        over[i] = True
                    else:
                        over[i] = False
                flagged = any_slack or any_over
            if any_slack:
                counters[C_SLACK_STEPS] += 1
            if any_over:
                counters[C_OVER_STEPS] += 1
            if j == 0:
                if any_slack:
                    counters[C_SLACK_SAMPLES] += 1
                # metrics on the true error at t_k
                ex = ref[0] - y[0]
                ey = ref[1] - y[1]
                ep = ref[2] - y[2]
                rho2 = ex * ex + ey * ey
                rho = np.sqrt(rho2)
                acc[A_ISE] += rho2 * dt
                acc[A_IAE] += rho * dt
                acc[A_ITAE] += t * rho * dt
                acc[A_SX] += ex * ex
                acc[A_SY] += ey * ey
                acc[A_SPHI] += ep * ep
                acc[A_N] += 1.0
                if rho > acc[A_MAXERR]:
                    acc[A_MAXERR] = rho
                un = 0.0
                tv = 0.0
                for i in range(m):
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
                if record and n_rec < rec_t.shape[0]:
                    rec_t[n_rec] = t
                    for a in range(3):
                        rec_X[n_rec, a] = y[a]
                        rec_Xdot[n_rec, a] = y[3 + a]
                        rec_s[n_rec, a] = s[a]
                        rec_w[n_rec, a] = wext[a]
                    for c in range(6):
                        rec_ref[n_rec, c] = ref[c]
                    for i in range(m):
                        rec_u[n_rec, i] = u_apply[i]
                        rec_tau[n_rec, i] = tau[i]
                    rec_lam[n_rec] = lam
                    n_rec += 1
            if any_slack and sensing[S_STOP_SLACK] > 0.0:  # at any sub-step, not only the first
                status = 2
                t_stop = ts
            if k == n_steps or status != 0:
                break
            # RK4 stages 2-4 (stage 1 is k1 above)
            for c in range(6):
                ytmp[c] = y[c] + 0.5 * hsub * k1[c]
            w_time = ts + 0.5 * hsub
            disturbance_wrench(w_time, d_sines, d_steps, d_table, d_dt, wext)
            plant_rhs(ytmp, u_apply, wext, geom_t, dyn_t, k2, J, Jd, Meq, rhs)
            for c in range(6):
                ytmp[c] = y[c] + 0.5 * hsub * k2[c]
            plant_rhs(ytmp, u_apply, wext, geom_t, dyn_t, k3, J, Jd, Meq, rhs)
            for c in range(6):
                ytmp[c] = y[c] + hsub * k3[c]
            w_time = ts + hsub
            disturbance_wrench(w_time, d_sines, d_steps, d_table, d_dt, wext)
            det = plant_rhs(ytmp, u_apply, wext, geom_t, dyn_t, k4, J, Jd, Meq, rhs)
            for c in range(6):
                y[c] += hsub / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c])
            reason = 0
            for c in range(6):
                if not np.isfinite(y[c]):
                    reason = 1
            if reason == 0 and (
                y[0] <= sensing[S_XMIN] or y[0] >= sensing[S_XMAX] or y[1] <= sensing[S_YMIN] or y[1] >= sensing[S_YMAX]
            ):
                reason = 2
            if reason == 0 and not det > 0.0:
                reason = 3
            if reason != 0:
                status = 1
                _event(events, counters, ts + hsub, DIVERGED, -1, reason)
                break
        counters[C_STEPS] = k
        if status != 0:
            if status != 1:
                _event(events, counters, t_stop, STOPPED, -1, status)
            break
    counters[C_STATUS] = status
    return n_rec


@dataclass
class Result:
    """Time series and events of one run (SI units; samples in rows).

    t (N,), X, Xdot, Xd, Xd_dot (N, 3), u (N, m) applied drum torques, tension (N, m),
    s (N, 3) sliding variable, disturbance (N, 3) wrench on the platform, internal_force (N,)
    the allocation's lambda (4 cables: the signed coefficient of the unit null vector, N m;
    m > 4 cables: ||N z||, the 2-norm of the null-space torques, N m). ``events`` is a list of dicts; ``counters`` and
    ``accumulators`` hold the run's counts and the metric sums over every control sample.
    """

    experiment: Experiment
    t: np.ndarray
    X: np.ndarray
    Xdot: np.ndarray
    Xd: np.ndarray
    Xd_dot: np.ndarray
    u: np.ndarray
    tension: np.ndarray
    s: np.ndarray
    disturbance: np.ndarray
    internal_force: np.ndarray
    events: list[dict[str, Any]]
    counters: dict[str, int]
    accumulators: dict[str, float]
    status: str
    message: str
    wall_time: float
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def error(self) -> np.ndarray:
        """e = X_d - X (eq. 28)."""
        return self.Xd - self.X

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def metrics(self, names: Iterable[str] | None = None) -> dict[str, float]:
        """The run's metrics (cdprlab.metrics.METRICS), or only those in ``names``."""
        from cdprlab.metrics import compute_metrics

        return compute_metrics(self, names=names)

    def write(self, folder: str | Path) -> Path:
        """Write the run to ``folder`` atomically (complete or absent)."""
        from cdprlab.io import write_result

        return write_result(self, Path(folder))


def simulate(experiment: Experiment) -> Result:
    """Run one experiment in the compiled closed loop."""
    exp = experiment
    sim = exp.simulation
    dt = sim.dt
    n = sim.n_steps
    X0 = start_pose(exp)
    nominal = exp.robot
    true = exp.true_robot
    if sim.check_workspace:
        from cdprlab.workspace import check_path

        check_path(exp)
    geom_t, dyn_t = true.packed()
    geom_n, dyn_n = nominal.packed()
    ctrl = exp.controller.build(nominal, X0, dt, n)
    constant_J, J0 = model_jacobian(exp.controller, nominal)
    traj_code, traj_params, traj_table = compile_trajectory(exp.trajectory, sim.duration, dt)
    seeds = np.random.SeedSequence(sim.seed).spawn(2)
    dist = compile_disturbance(exp.disturbance, sim.duration, seeds[0])
    anchors = np.asarray(true.anchors)
    sensing = np.array(
        [
            sim.position_noise,
            sim.angle_noise,
            sim.velocity_noise,
            sim.position_quantization,
            float(sim.computation_delay),
            float(sim.torque_saturation),
            float(sim.stop_on_slack),
            float(seeds[1].generate_state(1)[0] % (2**31)),
            anchors[:, 0].min(),
            anchors[:, 0].max(),
            anchors[:, 1].min(),
            anchors[:, 1].max(),
        ]
    )
    y0 = np.concatenate([X0, np.zeros(3)])
    m = nominal.cables
    n_rec = n // sim.record_every + 1
    # np.empty: the loop writes every field of each recorded row, and only those rows are kept
    rec = {
        "t": np.empty(n_rec),
        "X": np.empty((n_rec, 3)),
        "Xdot": np.empty((n_rec, 3)),
        "ref": np.empty((n_rec, 6)),
        "u": np.empty((n_rec, m)),
        "tension": np.empty((n_rec, m)),
        "s": np.empty((n_rec, 3)),
        "w": np.empty((n_rec, 3)),
        "lam": np.empty(n_rec),
    }
    events = np.zeros((sim.max_events, 4))
    counters = np.zeros(NCOUNT)
    acc = np.zeros(NACC)
    lo = nominal.tension_min + exp.allocation.margin
    hi = nominal.tension_max
    args = (
        n, dt, sim.substeps, sim.record_every,
        geom_t, dyn_t, geom_n, dyn_n, J0, constant_J,
        traj_code, traj_params, traj_table,
        dist.sines, dist.steps, dist.table, dist.table_dt,
        ctrl.code, ctrl.params, ctrl.state,
        ctrl.op1.code, ctrl.op1.params, ctrl.op1.state, ctrl.op2.code, ctrl.op2.params, ctrl.op2.state,
        ctrl.allocate, METHODS[exp.allocation.method], FALLBACKS[exp.allocation.fallback], lo, hi,
        sensing, y0,
        rec["t"], rec["X"], rec["Xdot"], rec["ref"], rec["u"], rec["tension"], rec["s"], rec["w"], rec["lam"],
        events, counters, acc,
    )  # fmt: skip
    # Load (or compile) the machine code before the clock starts: wall_time is the loop alone.
    loaded = time.perf_counter()
    _load_kernel(closed_loop, args)
    start = time.perf_counter()
    got = closed_loop(*args)
    wall = time.perf_counter() - start
    result = _make_result(exp, rec, got, events, counters, acc, wall)
    result.info["load_time"] = start - loaded
    return result


def _load_kernel(dispatcher, args) -> None:
    """Give ``dispatcher`` its machine code (from the disk cache, or by compiling) before the
    first call in a process, so that wall_time does not include the cache load. Later calls
    find it loaded (the loop's argument types never change) and skip this.
    """
    if not dispatcher.overloads:
        dispatcher.compile(tuple(typeof(a) for a in args))


def _make_result(exp, rec, got, events, counters, acc, wall) -> Result:
    ev = []
    for row in events[: int(counters[C_EVENTS])]:
        kind = int(row[1])
        item: dict[str, Any] = {"t": float(row[0]), "kind": EVENT_NAMES[kind]}
        if kind in (SLACK, OVER_TENSION, SATURATION):
            item["cable"] = int(row[2]) + 1
            item["value"] = float(row[3])
        elif kind == INFEASIBLE:
            item["value"] = float(row[3])
        elif kind == DIVERGED:
            item["reason"] = DIVERGENCE_REASONS.get(int(row[3]), "unknown")
        ev.append(item)
    status_code = int(counters[C_STATUS])
    status = STATUS_NAMES[status_code]
    message = status
    if status_code == 1:
        last = next(e for e in reversed(ev) if e["kind"] == "diverged") if ev else {"t": float("nan"), "reason": "?"}
        message = f"diverged at t = {last['t']:.4f} s: {last.get('reason')}"
    elif status_code == 2:
        first = next((e for e in ev if e["kind"] == "slack"), None)
        if first:
            message = f"stopped on slack: cable {first['cable']} at t = {first['t']:.4f} s ({first['value']:.3g} N)"
    names = ["events", "events_dropped", "slack_substeps", "over_tension_substeps", "infeasible_steps",
             "saturated_steps", "status", "steps", "slack_samples"]  # fmt: skip
    cnt = {k: int(v) for k, v in zip(names, counters, strict=True)}
    acc_names = ["ise", "iae", "itae", "effort", "total_variation", "max_error", "tension_min", "tension_max",
                 "sum_ex2", "sum_ey2", "sum_ephi2", "samples"]  # fmt: skip
    accd = {k: float(v) for k, v in zip(acc_names, acc, strict=True)}
    return Result(
        experiment=exp,
        t=rec["t"][:got],
        X=rec["X"][:got],
        Xdot=rec["Xdot"][:got],
        Xd=rec["ref"][:got, 0:3],
        Xd_dot=rec["ref"][:got, 3:6],
        u=rec["u"][:got],
        tension=rec["tension"][:got],
        s=rec["s"][:got],
        disturbance=rec["w"][:got],
        internal_force=rec["lam"][:got],
        events=ev,
        counters=cnt,
        accumulators=accd,
        status=status,
        message=message,
        wall_time=wall,
    )
