"""The joint-space drum controller (cdprlab.control.joint) against things it does not compute itself.

* ideal cables, rigid IK, exact model, at rest: the allocated feed-forward is a static equilibrium, so the
  platform stays put (to rounding);
* catenary cables at a static pose: the rigid IK's steady error against the first-order prediction
  J^+ (L0_sag - L0_rigid), L0_sag from the tested Python IK (cables.sag_compensated_lengths) with the
  robot's own static tensions (robot.distribute_tensions), and the catenary IK's error against it;
* theta_d' = J X_d' / r against central differences of the reference lengths along the path;
* the ConfigErrors of bad gains, of the catenary IK without cable data, of a robot without drums.
"""

from __future__ import annotations

import numpy as np
import pytest

from cdprlab import cables as cb
from cdprlab.control import joint
from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.simulation import build_run, simulate
from cdprlab.spatial_paths import sample_spatial

GOAL = [1.0, 0.5, 2.5, 0.9950041652780258, 0.0, 0.0, 0.09983341664682815]
# exact model, a static pose, encoders fine enough that their quantisation does not matter
STATIC = {
    "uncertainty.mass_scale": 1.0,
    "uncertainty.inertia_scale": 1.0,
    "trajectory.start": GOAL,
    "trajectory.goal": GOAL,
    "sensing.counts_per_rev": 2**40,
    "simulation.duration": 4.0,
    # stiff drum loops, so the servo's own compliance (r (tau - tau_ff) / Kp per drum) is small against the sag
    "controller.Kp": 1e4,
    "controller.Kd": 75.0,
}


def _static(reference_lengths: str, **extra):
    exp = load_experiment("cogiro-sag-joint", {**STATIC, "controller.reference_lengths": reference_lengths, **extra})
    return exp, simulate(exp)


def test_ideal_cables_rigid_ik_hold_the_pose():
    """Rigid cables and rigid IK: u_ff = -r tau_ff holds the platform where it is (no drum-angle error)."""
    exp, res = _static("rigid", **{"cables.model": "ideal"})
    assert res.completed
    err = np.abs(res.error[:, :3]).max()
    assert err < 1e-9, err
    assert np.abs(res.Xdot).max() < 1e-8


def test_catenary_ik_removes_the_steady_sag_error():
    """At a static pose the rigid IK leaves the platform where J^+ (L0_sag - L0_rigid) says (first order), and
    the IK with sag cuts the steady error by two orders of magnitude (left: the hefty approximation of the
    end-force directions, docs/cables.md)."""
    exp, rigid = _static("rigid")
    _, sag = _static("catenary")
    assert rigid.completed and sag.completed
    k3 = np.searchsorted(rigid.t, 3.0)
    e_rigid, e_sag = rigid.error[-1, :3], sag.error[-1, :3]
    assert np.allclose(rigid.error[k3, :3], e_rigid, atol=1e-6)  # steady
    # first-order prediction from the tested Python IK and the robot's own static tensions
    robot, c = exp.robot, exp.cables
    X = np.asarray(GOAL)
    lo = np.asarray(robot.tension_bounds()[0]) + exp.allocation.margin
    tau = robot.distribute_tensions(X, -robot.gravity_wrench(X), lo)
    m = robot.cables
    L0_sag, _ = cb.sag_compensated_lengths(
        np.asarray(robot.anchors), robot.platform_points(X), tau, np.full(m, c.EA), np.full(m, c.mass_per_length * 9.81)
    )  # fmt: skip
    predicted = np.linalg.pinv(robot.jacobian(X)) @ (L0_sag - robot.cable_lengths(X))
    rel = np.linalg.norm(e_rigid - predicted[:3]) / np.linalg.norm(predicted[:3])
    assert rel < 0.05, (e_rigid, predicted[:3], rel)  # measured 2.6 % at Kp = 1000 N m/rad
    assert np.linalg.norm(e_rigid) > 0.01  # centimetres
    assert np.linalg.norm(e_sag) < np.linalg.norm(e_rigid) / 100.0, (e_sag, e_rigid)


def test_elastic_ik_is_the_stretch():
    """The kernel with w = 0 gives the elastic stretch L0 = L EA / (EA + T) (what the catenary IK does for elastic
    cables)."""
    x, z, T, EA = 3.0, 4.0, 500.0, 1e6
    L0, H, V, _, status = cb.catenary_unstrained_length_kernel(x, z, T, EA, 0.0, cb.NEWTON_TOL, cb.NEWTON_MAX_ITER)
    assert status == cb.CONVERGED
    assert L0 == pytest.approx(5.0 * EA / (EA + T), rel=1e-12)
    assert (H, V) == pytest.approx((T * 0.6, T * 0.8), rel=1e-10)


@pytest.mark.parametrize("reference_lengths", ["rigid", "catenary"])
def test_reference_rate_is_the_derivative_of_the_reference_lengths(reference_lengths):
    """theta_d' = J(X_d) X_d' / r against central differences of theta_d along the path (exact for the
    chords; for the catenary IK it leaves out the rate of the sag correction, measured small)."""
    exp = load_experiment("cogiro-sag-joint", {"controller.reference_lengths": reference_lengths})
    run = build_run(exp)
    ctrl = run.components["controller"].data
    ref = ctrl[joint.D_REF]
    model = run.components["nominal"].data
    n, m = 6, exp.robot.cables
    e, ed, xdd, out, s = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(m), np.zeros(n)
    dt = exp.simulation.dt
    h = 1e-4
    t = 2.5  # mid-move, fastest
    rows = sample_spatial(exp.trajectory, [t - h, t, t + h], dt)
    thetas = []
    for row in rows:
        ref[:] = row
        joint.joint_pd_step(ctrl, model, dt, e, ed, xdd, out, s)
        thetas.append(ctrl[joint.D_THETA_D].copy())
        if len(thetas) == 2:
            rate = ctrl[joint.D_RATE_D].copy()
    fd = (thetas[2] - thetas[0]) / (2 * h)
    scale = np.abs(fd).max()
    tol = 1e-6 if reference_lengths == "rigid" else 2e-3
    assert np.abs(rate - fd).max() < tol * scale, (rate, fd)


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ({"controller.Kp": -1.0}, "controller.Kp"),
        ({"controller.Kd": [1.0, 2.0]}, "controller.Kd"),
        ({"controller.Kp": "stiff"}, "controller.Kp"),
        ({"controller.reference_lengths": "sagging"}, "controller.reference_lengths"),
        ({"controller.reference_lengths": "catenary", "cables.model": "ideal"}, "controller.reference_lengths"),
        ({"controller.reference_lengths": "catenary", "cables.model": "hefty"}, "controller.reference_lengths"),
        ({"robot.rotor_inertia": 0.0, "cables.model": "ideal"}, "controller.type"),
        ({"sensing.type": "true-state"}, "sensing.type"),
    ],
)
def test_bad_settings_name_the_key(overrides, key):
    with pytest.raises(ConfigError) as info:
        build_run(load_experiment("cogiro-sag-compensated", overrides))
    assert info.value.key == key
    assert "cogiro-sag-compensated" in str(info.value)


def test_planar_robot_is_refused():
    with pytest.raises(ConfigError) as info:
        load_experiment("paper-case2", {"controller.type": "joint-pd", "sensing.type": "encoders"})
    assert info.value.key == "controller.type"


def test_stepping_api_refuses_a_joint_space_controller():
    """controller_for takes a pose measurement; the drum angles would never be updated, so it refuses."""
    from cdprlab import controller_for

    with pytest.raises(ConfigError) as info:
        controller_for(load_experiment("cogiro-sag-joint"))
    assert info.value.key == "controller.type"
