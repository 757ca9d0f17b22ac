"""Caputo methods and switching functions as registered strategies, seen from the controllers and the configuration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numba import njit

from cdprlab.control import FractionalPID, FractionalSMC
from cdprlab.control.switching import SWITCHING, switch, switching_function
from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.fractional import METHODS
from cdprlab.simulation import simulate

SHORT = {"simulation.duration": 0.6}


@njit(cache=False)
def _apply(code, xs, width, out):
    for i in range(xs.size):
        out[i] = switch(code, xs[i], width)


@pytest.mark.parametrize("name", list(SWITCHING))
def test_generated_switching_dispatcher_is_each_function(name):
    """The dispatcher generated from the registry against each function's definition written with NumPy."""
    xs = np.linspace(-0.1, 0.1, 2001)
    phi = 0.02
    expected = {"sign": np.sign(xs), "sat": np.clip(xs / phi, -1.0, 1.0), "tanh": np.tanh(xs / phi)}[name]
    out = np.empty_like(xs)
    _apply(switching_function(name, phi).code, xs, phi, out)
    np.testing.assert_allclose(out, expected, rtol=1e-15, atol=0.0)
    assert SWITCHING[name].continuous == (name != "sign")


def test_controllers_document_and_validate_the_registries():
    for cls in (FractionalSMC, FractionalPID):
        docs = {f.name: f.metadata.get("doc", "") for f in dataclasses.fields(cls)}
        assert all(name in docs["fractional_method"] for name in METHODS)
    docs = {f.name: f.metadata.get("doc", "") for f in dataclasses.fields(FractionalSMC)}
    assert all(name in docs["switching"] for name in SWITCHING)
    with pytest.raises(ConfigError, match="controller.fractional_method"):
        load_experiment("paper-case2", {"controller.fractional_method": "l3"})
    with pytest.raises(ConfigError) as info:
        load_experiment(
            "paper-case2", {"controller.fractional_method": "gl-short", "controller.fractional_options": {"memory": -1}}
        )
    assert info.value.key == "controller.fractional_options.memory"
    with pytest.raises(ConfigError) as info:
        load_experiment("paper-case2", {"controller.fractional_options": {"memory": 1.0}})
    assert info.value.key == "controller.fractional_options.memory" and "fast-l1" in info.value.problem


def test_method_options_reach_the_loop():
    """gl-short's memory from [controller.fractional_options] changes the run (and the default is 1 s)."""
    base = {**SHORT, "controller.fractional_method": "gl-short"}
    default = simulate(load_experiment("paper-case2", base))
    same = simulate(load_experiment("paper-case2", {**base, "controller.fractional_options": {"memory": 1.0}}))
    short = simulate(load_experiment("paper-case2", {**base, "controller.fractional_options": {"memory_steps": 20}}))
    np.testing.assert_array_equal(default.s, same.s)
    assert np.abs(short.s - default.s).max() > 1e-6


def test_the_new_method_runs_in_the_controller_like_l1():
    """L1-2 needs no change outside its file and its registry line: the FO-SMC runs on it, and its sliding
    variable stays within the two schemes' difference (both approximate the same D^alpha e) of L1's."""
    l1 = simulate(load_experiment("paper-case2", {**SHORT, "controller.fractional_method": "l1"}))
    l12 = simulate(load_experiment("paper-case2", {**SHORT, "controller.fractional_method": "l1-2"}))
    assert l12.completed
    assert 0.0 < np.abs(l12.s - l1.s).max() < 0.05 * np.abs(l1.s).max()
