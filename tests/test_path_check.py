"""The compiled pre-run workspace check decides like the plain Python path (Robot.contains and the
linear program of distribute_tensions), for the 4-cable and the 8-cable robot."""

import numpy as np
import pytest

from cdprlab.errors import ConfigError, WorkspaceError
from cdprlab.experiment import load_experiment
from cdprlab.path_check import _check_samples, check_path
from cdprlab.trajectory import sample

CASES = [(r, tmax, period) for r in (0.2, 0.5, 0.7) for tmax in (60.0, 20.0, 12.0) for period in (5.0, 1.2)]


def first_failure(fn):
    try:
        fn()
    except WorkspaceError as exc:
        return str(exc).split("t = ")[1].split(" s")[0]
    return None


@pytest.mark.parametrize("preset", ["planar8-fosmc", "paper-case2"])
def test_compiled_check_agrees_with_the_python_path(preset):
    decisions = []
    for radius, tmax, period in CASES:
        overrides = {
            "simulation.check_workspace": False,
            "simulation.duration": 3.0,
            "simulation.initial_offset": [0, 0, 0],
            "trajectory.radius": radius,
            "trajectory.period": period,
            "robot.tension_max": tmax,
        }
        try:
            exp = load_experiment(preset, overrides)
        except ConfigError:  # e.g. the start pose of a large circle outside the frame
            continue
        times = np.arange(0.0, exp.simulation.duration + 0.005, 0.01)
        fast = first_failure(lambda exp=exp: check_path(exp))
        slow = first_failure(lambda exp=exp, times=times: _check_samples(exp, times, sample(exp.trajectory, times)))
        assert fast == slow, (radius, tmax, period)
        decisions.append(slow is None)
    assert any(decisions) and not all(decisions)  # both outcomes were exercised
