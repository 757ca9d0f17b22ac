"""Gains of a spatial run's [controller]: a number (the same on every channel), n = 6 diagonal
entries, or a 6 x 6 matrix, checked for the robot's n when the experiment is loaded.

A list of six equal values must be the scalar run exactly (the same matrix reaches the same
compiled step: compared with array_equal); a list of six different values must change the run
(the list is used, not replaced by its first entry); a wrong length is one clear ConfigError.
"""

import numpy as np
import pytest

from cdprlab.control import parse_gain
from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate

SHORT = {"simulation.duration": 0.3}


def _run(overrides):
    return simulate(load_experiment("ipanema3-helix", {**SHORT, **overrides}))


def test_six_equal_gains_give_the_scalar_run_bit_for_bit():
    scalar = _run({"controller.Lambda": 10.0, "controller.K": 4.0})
    listed = _run({"controller.Lambda": [10.0] * 6, "controller.K": [4.0] * 6})
    assert scalar.completed and listed.completed
    for name in ("X", "Xdot", "u", "tension", "s"):
        np.testing.assert_array_equal(getattr(listed, name), getattr(scalar, name), err_msg=name)


def test_six_different_gains_change_the_run_on_their_channel():
    base = _run({"controller.K": 4.0})
    other = _run({"controller.K": [4.0, 4.0, 4.0, 4.0, 4.0, 40.0]})
    assert not np.array_equal(other.u, base.u)
    assert not np.array_equal(other.s, base.s)


def test_a_six_list_is_the_diagonal_matrix():
    values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    np.testing.assert_array_equal(parse_gain(values, "f", "controller.K", n=6), np.diag(values))


@pytest.mark.parametrize("key", ["controller.Lambda", "controller.K"])
def test_a_gain_of_the_wrong_length_names_the_file_the_key_and_the_length(key):
    with pytest.raises(ConfigError) as err:
        load_experiment("ipanema3-helix", {key: [10.0, 10.0, 10.0]})
    text = str(err.value)
    assert key in text and "6 diagonal entries" in text and "ipanema3-helix" in text


def test_super_twisting_gains_per_channel_have_the_robot_length():
    with pytest.raises(ConfigError, match=r"controller\.k1.*6 numbers"):
        load_experiment("ipanema3-helix", {"controller.type": "super-twisting", "controller.Lambda": 10.0})
