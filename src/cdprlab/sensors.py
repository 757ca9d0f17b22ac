"""The loop's sensor component on what a robot measures: drum encoders, forward kinematics, a velocity filter.

Chain per control sample t_k (docs/sensing.md, "In the loop"): the true cable lengths L(X) of the
plant state (the true robot's geometry) -> drum angles q = (L - L_home) / r_eff -> encoder counts
(:func:`cdprlab.sensing.encoder_counts`) -> the lengths the controller believes
(:func:`cdprlab.sensing.lengths_from_counts`, nominal drum) -> the pose by warm-started forward
kinematics on the nominal geometry (:func:`cdprlab.sensing.fk_solve`, scratch built once) -> the
twist by :func:`cdprlab.sensing.velocity_filter`; optionally delivered one sample late. A solve
that does not converge is recorded as an ``fk-failed`` event and counted; the controller then gets
the last iterate. With ``fk = "differential"`` the pose between corrections is the previous estimate
moved by J^+ (l_k - l_(k-1)) (:func:`cdprlab.sensing.differential_fk_step`), and the least-squares solve
runs only every ``fk_correction_every`` samples (warm-started from that prediction). Every
sample's measured pose, twist and true pose are kept for the estimation error metrics. Works for
planar (pose 3) and spatial (pose 7) geometries alike.

On a cable plant (elastic or catenary cables, docs/cables.md) the drum angles are states of the plant and
the encoders read them (the drum pays out unstrained length, so the FK then ignores stretch and sag).
The measured drum angles and their filtered difference are also kept for a joint-space controller
(:mod:`cdprlab.control.joint`), which build_run links to them (docs/extending.md).

Encoder offset: both kinds count from a seeded phase phi_i in [0, 1) count at the start pose. An
absolute encoder's phase is calibrated (known), so its error is the zero-mean quantisation; a
relative encoder's is not (the controller takes the middle of the count), so its lengths carry an
unknown constant error of (phi_i - 1/2) counts, at most half a count, on top (what homing leaves,
docs/sensing.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.component import Built
from cdprlab.core.kernels import C_FK_FAILED, FK_FAILED, JIT, event
from cdprlab.errors import ConfigError
from cdprlab.sensing import (
    FK_CONVERGED,
    Encoder,
    _fk_residual,
    differential_fk_step,
    encoder_counts,
    fk_solve,
    fk_work,
    lengths_from_counts,
    velocity_filter,
)

SENSING_TYPES = ("true-state", "encoders")
FK_MODES = ("full", "differential")

# offsets in the parameter vector
P_CPR, P_PER_COUNT, P_INV_REFF, P_TOL, P_MAX_ITER, P_BETA, P_DT, P_DELAY, P_K, P_FK_MODE, P_EVERY = range(11)


@dataclass(frozen=True)
class Sensing:
    """What the controller measures: ``type = "true-state"`` (the [simulation] measurement options) or
    ``"encoders"`` (drum encoders and forward kinematics; the keys below)."""

    type: str = field("true-state", doc="true-state (the plant state plus [simulation] noise) or encoders")
    counts_per_rev: int = field(131072, doc="encoder counts per drum revolution (encoders)")
    absolute: bool = field(False, doc="absolute encoders (calibrated phase); false: relative, unknown phase")
    pitch: float = field(0.0, check="nonnegative", doc="drum groove pitch (m per turn); 0 = plain drum")
    measurement_delay: bool = field(False, doc="the controller gets the measurement of the previous sample")
    velocity_cutoff: float = field(
        100.0, check="nonnegative", doc="cut-off of the low-pass on the pose difference (Hz); 0 = raw difference"
    )
    fk_tolerance: float = field(1e-12, check="positive", doc="forward kinematics stops below this step (m, rad)")
    fk_max_iterations: int = field(50, doc="forward kinematics iterations per sample before an fk-failed event")
    fk: str = field(
        "full", doc="full (least squares every sample) or differential (X += J^+ dl, least squares every N samples)"
    )
    fk_correction_every: int = field(
        1, doc="differential: samples between least-squares corrections (1 = every sample, as full)"
    )
    current_estimate: bool = field(False, doc="record tension estimates from the motor currents")
    current_noise: float = field(0.0, check="nonnegative", doc="std of the motor-current tension estimate (N)")
    current_friction_bias: float = field(
        0.0, doc="bias of the motor-current tension estimate from unmodelled drum friction (N)"
    )
    load_cells: bool = field(False, doc="record load-cell tensions")
    load_cell_noise: float = field(0.0, check="nonnegative", doc="std of the load-cell tensions (N)")

    def check(self, source: str) -> None:
        if self.type not in SENSING_TYPES:
            raise ConfigError(source, "sensing.type", f"unknown {self.type!r} (known: {', '.join(SENSING_TYPES)})")
        if isinstance(self.counts_per_rev, bool) or self.counts_per_rev < 1:
            raise ConfigError(source, "sensing.counts_per_rev", f"must be an integer >= 1, got {self.counts_per_rev}")
        if self.fk_max_iterations < 1:
            raise ConfigError(source, "sensing.fk_max_iterations", f"must be >= 1, got {self.fk_max_iterations}")
        if self.fk not in FK_MODES:
            raise ConfigError(source, "sensing.fk", f"unknown {self.fk!r} (known: {', '.join(FK_MODES)})")
        every = self.fk_correction_every
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ConfigError(source, "sensing.fk_correction_every", f"must be an integer >= 1, got {every!r}")
        if self.fk == "full" and every != 1:
            raise ConfigError(
                source,
                "sensing.fk_correction_every",
                f'applies to fk = "differential" only (fk is "full"), got {every}',
            )

    @property
    def encoder(self) -> Encoder:
        return Encoder(self.counts_per_rev, self.absolute, self.pitch)

    def build(self, nominal_robot, true_robot, start, guess, dt: float, n_steps: int, seed) -> Built:
        """The encoder sensor's arrays (``type = "encoders"``).

        Parameters
        ----------
        nominal_robot, true_robot : Robot or SpatialRobot
            The controller's geometry (FK, drum) and the plant's (true lengths, drum).
        start : ndarray, shape (pose size,)
            The plant's start pose, where the encoders' drum angles are zero.
        guess : ndarray, shape (pose size,)
            The pose the controller believes it starts at (the path's first pose): the first warm start.
        dt : float
            Control period (s).
        n_steps : int
            Control periods of the run (the measurement history holds n_steps + 1 samples).
        seed : numpy.random.SeedSequence
            Seeds the encoders' phases.
        """
        geom_true = np.ascontiguousarray(true_robot.geometry, float)
        geom_nom = np.ascontiguousarray(nominal_robot.geometry, float)
        m = geom_nom.shape[0]
        p = int(np.asarray(start).shape[0])
        n = 3 if p == 3 else 6
        enc = self.encoder
        per_count = enc.resolution(nominal_robot.drum_radius)
        phase = np.random.default_rng(seed).random(m)
        L_home_nom = nominal_robot.cable_lengths(np.asarray(start, float))
        L_home_true = true_robot.cable_lengths(np.asarray(start, float))
        # counts at q = 0 are floor(phase) = 0; an absolute encoder's phase is calibrated, a relative one's is
        # taken as the middle of the count (the best guess without homing to sub-count level)
        lengths_ref = L_home_nom - (phase if self.absolute else 0.5) * per_count
        beta = 1.0 if self.velocity_cutoff == 0.0 else 1.0 - np.exp(-2.0 * np.pi * self.velocity_cutoff * dt)
        par = np.zeros(11)
        par[P_CPR] = float(self.counts_per_rev)
        par[P_PER_COUNT] = per_count
        par[P_INV_REFF] = 1.0 / enc.length_per_radian(true_robot.drum_radius)
        par[P_TOL] = self.fk_tolerance
        par[P_MAX_ITER] = float(self.fk_max_iterations)
        par[P_BETA] = beta
        par[P_DT] = dt
        par[P_DELAY] = float(self.measurement_delay)
        par[P_FK_MODE] = float(FK_MODES.index(self.fk))
        par[P_EVERY] = float(self.fk_correction_every)
        N = n_steps + 1
        data: tuple[Any, ...] = (
            geom_true, geom_nom, par, phase, np.zeros(m), np.zeros(m), lengths_ref, L_home_true,
            np.empty(m), np.ones(m), np.array(guess, float), np.empty(p), np.zeros(n), np.empty(n),
            fk_work(m, n), np.empty((3, 3)), np.empty(m), np.empty((m, n)), np.empty(8), np.empty(p), np.zeros(n),
            np.full((N, p), np.nan), np.full((N, p), np.nan), np.full((N, n), np.nan), np.full((N, 2), np.nan),
            np.zeros(m),
        )  # fmt: skip
        # the drum angles the encoders measure, and their filtered difference, for a joint-space controller
        # (cdprlab.control.joint reads S_THETA and S_THETA_RATE, linked by build_run); offset: counts to angle
        offset = 0.5 - (phase if self.absolute else np.full(m, 0.5))
        data = data + (np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), offset)
        steps = {"sense": f"{__name__}:sense_encoders", "sensor_init": f"{__name__}:init_encoders"}
        info = {"history": (21, 22, 23, 24), "per_count": per_count, "drum_angles": S_THETA, "drum_rates": S_THETA_RATE}
        return Built(steps, data, info)


# indices of the data tuple
(
    S_GEOM_TRUE, S_GEOM_NOM, S_PAR, S_PHASE, S_COUNTS, S_COUNTS_REF, S_LREF, S_LHOME, S_L, S_ONES, S_XEST,
    S_XPREV, S_XDPREV, S_XDNEW, S_WORK, S_R, S_RES, S_G, S_TMP, S_XOUT, S_XDOUT, S_HM, S_HT, S_HV, S_HFK, S_LPREV,
    S_THETA, S_THETA_RATE, S_THETA_PREV, S_RATE_PREV, S_THETA_OFFSET,
) = range(31)  # fmt: skip


@njit(**JIT)
def init_encoders(sensor):
    """Counts at the start pose (drum angles zero) and the sample counter."""
    par = sensor[S_PAR]
    par[P_K] = 0.0
    for i in range(sensor[S_COUNTS_REF].shape[0]):
        sensor[S_COUNTS_REF][i] = np.floor(sensor[S_PHASE][i])


@njit(**JIT)
def true_lengths(geom, X, ones, R, res, G, L):
    """Cable lengths |p + R b_i - a_i| at pose X, from the FK residual at unit lengths: r_i = (L_i^2 - 1) / 2."""
    _fk_residual(geom, ones, X, R, res, G)
    for i in range(L.shape[0]):
        L[i] = np.sqrt(1.0 + 2.0 * res[i])


@njit(**JIT)
def _drum_angles(sensor, par, k):
    """The measured drum angles (rad, the centre of the count relative to the start) and their filtered
    difference (rad/s, the velocity filter's low-pass; zero at the first sample), one sample late with
    ``measurement_delay``."""
    counts, ref, off = sensor[S_COUNTS], sensor[S_COUNTS_REF], sensor[S_THETA_OFFSET]
    out, rate, prev, rprev = sensor[S_THETA], sensor[S_THETA_RATE], sensor[S_THETA_PREV], sensor[S_RATE_PREV]
    per = 2.0 * np.pi / par[P_CPR]
    beta = par[P_BETA]
    delayed = par[P_DELAY] > 0.0 and k > 0
    for i in range(counts.shape[0]):
        th = (counts[i] - ref[i] + off[i]) * per
        rt = 0.0 if k == 0 else (1.0 - beta) * rprev[i] + beta * (th - prev[i]) / par[P_DT]
        out[i] = prev[i] if delayed else th
        rate[i] = rprev[i] if delayed else rt
        prev[i] = th
        rprev[i] = rt


@njit(**JIT)
def sense_encoders(y, sensor, t, Xm, Xdm, events, counters):
    """Encoders -> lengths -> warm-started FK (or differential FK) -> pose, filtered difference -> twist
    (module docstring)."""
    par = sensor[S_PAR]
    L, Xest, Xprev, Xdprev, Xdnew = sensor[S_L], sensor[S_XEST], sensor[S_XPREV], sensor[S_XDPREV], sensor[S_XDNEW]
    Xout, Xdout = sensor[S_XOUT], sensor[S_XDOUT]
    k = int(par[P_K])
    p = Xm.shape[0]
    n = Xdm.shape[0]
    m = L.shape[0]
    if y.shape[0] >= p + n + 2 * m:  # a cable plant: the drum angles are states (the drum pays out L0, not L)
        for i in range(m):
            L[i] = y[p + n + i]
    else:  # rigid cables: the drum angle follows the chord
        true_lengths(sensor[S_GEOM_TRUE], y[:p], sensor[S_ONES], sensor[S_R], sensor[S_RES], sensor[S_G], L)
        for i in range(m):
            L[i] = (L[i] - sensor[S_LHOME][i]) * par[P_INV_REFF]  # the drum angle (rad)
    encoder_counts(L, par[P_CPR], sensor[S_PHASE], sensor[S_COUNTS])
    _drum_angles(sensor, par, k)
    lengths_from_counts(sensor[S_COUNTS], sensor[S_COUNTS_REF], sensor[S_LREF], par[P_PER_COUNT], L)
    for a in range(p):
        Xprev[a] = Xest[a]
    correct = True
    if par[P_FK_MODE] > 0.0 and k > 0:  # differential: predict; a singular J^T J falls back to the solve
        moved = differential_fk_step(sensor[S_GEOM_NOM], sensor[S_LPREV], L, Xest, sensor[S_WORK])
        correct = k % int(par[P_EVERY]) == 0 or not moved
    iters = 0
    residual = np.nan  # no least-squares fit on a differential-only sample
    if correct:
        status, iters, residual = fk_solve(
            sensor[S_GEOM_NOM], L, Xest, par[P_TOL], int(par[P_MAX_ITER]), sensor[S_WORK]
        )
        if status != FK_CONVERGED:
            counters[C_FK_FAILED] += 1
            event(events, counters, t, FK_FAILED, status, residual)
    for i in range(L.shape[0]):
        sensor[S_LPREV][i] = L[i]
    if k == 0:
        for a in range(n):
            Xdnew[a] = 0.0  # the platform starts at rest and the controller knows it
    else:
        velocity_filter(Xest, Xprev, Xdprev, par[P_DT], par[P_BETA], Xdnew, sensor[S_TMP])
    delayed = par[P_DELAY] > 0.0 and k > 0
    for a in range(p):
        Xm[a] = Xout[a] if delayed else Xest[a]
        Xout[a] = Xest[a]
    for a in range(n):
        Xdm[a] = Xdout[a] if delayed else Xdnew[a]
        Xdout[a] = Xdnew[a]
        Xdprev[a] = Xdnew[a]
    hm, ht, hv, hfk = sensor[S_HM], sensor[S_HT], sensor[S_HV], sensor[S_HFK]
    if k < hm.shape[0]:
        for a in range(p):
            hm[k, a] = Xm[a]
            ht[k, a] = y[a]
        for a in range(n):
            hv[k, a] = Xdm[a]
        hfk[k, 0] = iters
        hfk[k, 1] = residual
    par[P_K] = k + 1.0
