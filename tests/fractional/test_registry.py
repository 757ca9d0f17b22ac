"""The one registry of Caputo methods: codes, options, the docs' table, no second list in the library."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from cdprlab.fractional import METHOD_CODES, METHODS, Caputo, OptionError, caputo, method_spec, method_table
from cdprlab.fractional.gl import GLShort
from cdprlab.fractional.method import P_CODE

ROOT = Path(__file__).resolve().parents[2]


def test_codes_are_registry_positions_and_reach_the_kernel():
    assert list(METHOD_CODES) == list(METHODS)
    for name, code in METHOD_CODES.items():
        op = Caputo(0.5, 1e-2, channels=2, method=name)
        assert op.code == code == int(op.params[P_CODE])
        assert op.method == name and isinstance(op.spec, METHODS[name])


def test_docs_table_is_the_registry():
    """docs/fractional.md carries method_table() verbatim (regenerate it from the registry when this fails)."""
    assert method_table() in (ROOT / "docs" / "fractional.md").read_text()


def test_method_objects_carry_their_options():
    x = np.sin(np.arange(500) * 1e-2)[:, None]
    by_name = caputo(x, 0.4, 1e-2, method="gl-short", memory=0.5)
    by_object = caputo(x, 0.4, 1e-2, method=GLShort(memory=0.5))
    assert np.array_equal(by_name, by_object)
    assert not np.array_equal(by_name, caputo(x, 0.4, 1e-2, method="gl-short"))  # the option is used
    with pytest.raises(ValueError, match="not beside"):
        Caputo(0.4, 1e-2, method=GLShort(), memory=0.5)


@pytest.mark.parametrize(
    ("name", "options", "key"),
    [
        ("gl-short", {"memory": 0.0}, "memory"),
        ("gl-short", {"memory_steps": 1.5}, "memory_steps"),
        ("oustaloup", {"band": (1.0, 0.5)}, "band"),
        ("oustaloup", {"order": 0}, "order"),
        ("fast-l1", {"tol": 2.0}, "tol"),
        ("l1", {"memory": 1.0}, "memory"),
    ],
)
def test_each_method_validates_its_options(name, options, key):
    with pytest.raises(OptionError) as info:
        method_spec(name, options)
    assert info.value.key == key


def test_no_second_list_of_method_names_in_the_library():
    """A method's name appears in its own module and nowhere else in the library's code (cdprlab.fotf's
    frequency-domain "oustaloup" is another thing: a transfer function, not an online operator)."""
    src = ROOT / "src" / "cdprlab"
    for name, cls in METHODS.items():
        if name == "fast-l1":
            continue  # the default, named where defaults are given (presets, Caputo's signature)
        own = Path(__import__(cls.__module__, fromlist=["x"]).__file__).resolve()
        pattern = re.compile(rf"[\"']{re.escape(name)}[\"']")
        hits = [
            p.relative_to(src).as_posix()
            for p in src.rglob("*.py")
            if p.resolve() != own and p.name != "methods.py" and "fotf" not in p.parts and pattern.search(p.read_text())
        ]
        assert hits == [], f"{name!r} is also listed in {hits}"
