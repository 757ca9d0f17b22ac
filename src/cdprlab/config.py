"""Turning TOML mappings into frozen dataclasses, with one clear error per mistake.

A configuration section is a frozen dataclass whose fields are the keys of the file.
:func:`build` checks unknown keys (typos), types, finiteness and the per-field rules
given in the field metadata, and raises :class:`~cdprlab.errors.ConfigError` naming the
file, the dotted key and the problem.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from cdprlab.errors import ConfigError

T = TypeVar("T")


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; a syntax error becomes a ConfigError naming the file."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(str(path), "", "file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "", f"not valid TOML ({exc})") from None


def field(default: Any = dataclasses.MISSING, *, doc: str = "", check: str = "", **kw: Any) -> Any:
    """A dataclass field with a documentation string and a simple value rule.

    ``check`` is one of "", "positive", "nonnegative", "fraction" (0..1), "unit" ((0, 1]).
    """
    metadata = {"doc": doc, "check": check}
    if isinstance(default, list | dict):
        value = default
        return dataclasses.field(default_factory=lambda: type(value)(value), metadata=metadata, **kw)
    return dataclasses.field(default=default, metadata=metadata, **kw)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _check_number(value: Any, source: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(source, key, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(source, key, f"must be finite, got {value!r}")
    return x


def coerce(value: Any, tp: Any, source: str, key: str) -> Any:
    """Convert a TOML value to the annotated type ``tp`` or raise ConfigError."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return coerce(value, arg, source, key)
            except ConfigError as exc:
                errors.append(exc.problem)
        raise ConfigError(source, key, "; ".join(errors))
    if tp is float:
        return _check_number(value, source, key)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(source, key, f"expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(source, key, f"expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(source, key, f"expected a string, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(source, key, f"expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(coerce(v, args[0], source, f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(source, key, f"expected {len(args)} values, got {len(value)}")
        return tuple(coerce(v, a, source, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if tp is Any:
        return value
    raise ConfigError(source, key, f"unsupported type {_type_name(tp)}")  # pragma: no cover


def _apply_check(value: Any, check: str, source: str, key: str) -> None:
    if not check or value is None:
        return
    values = value if isinstance(value, tuple) else (value,)
    flat: list[float] = []
    for v in values:
        if isinstance(v, tuple):
            flat.extend(v)
        else:
            flat.append(v)
    for v in flat:
        if not isinstance(v, int | float):
            continue
        if check == "positive" and not v > 0:
            raise ConfigError(source, key, f"must be positive, got {v!r}")
        if check == "nonnegative" and not v >= 0:
            raise ConfigError(source, key, f"must be non-negative, got {v!r}")
        if check == "fraction" and not 0 <= v <= 1:
            raise ConfigError(source, key, f"must lie in [0, 1], got {v!r}")
        if check == "unit" and not 0 < v <= 1:
            raise ConfigError(source, key, f"must lie in (0, 1], got {v!r}")


def build(cls: type[T], data: Mapping[str, Any], source: str, prefix: str) -> T:
    """Build the frozen dataclass ``cls`` from ``data`` (a TOML table).

    ``prefix`` is the dotted path of the table (e.g. "controller") used in messages.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(source, prefix, f"expected a table, got {data!r}")
    hints, fields = _schema(cls)  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        known = ", ".join(sorted(fields))
        raise ConfigError(source, _join(prefix, unknown[0]), f"unknown key (known keys: {known})")
    kwargs = {}
    for name, f in fields.items():
        key = _join(prefix, name)
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(source, key, "missing required key")
            continue
        value = coerce(data[name], hints[name], source, key)
        _apply_check(value, f.metadata.get("check", ""), source, key)
        kwargs[name] = value
    return cls(**kwargs)


@functools.cache
def _schema(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field]]:
    """The resolved type hints and the fields of a dataclass (resolving the hints costs ~0.1 ms)."""
    return typing.get_type_hints(cls), {f.name: f for f in dataclasses.fields(cls)}


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def to_mapping(obj: Any) -> dict[str, Any]:
    """A dataclass as a TOML-ready mapping (tuples become lists, None dropped)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if value is None:
            continue
        out[f.name] = _plain(value)
    return out


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_mapping(value)
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def dumps_toml(data: Mapping[str, Any]) -> str:
    """Write a nested mapping of plain values as TOML (tables, arrays, numbers, strings)."""
    lines: list[str] = []
    scalars = {k: v for k, v in data.items() if not isinstance(v, Mapping)}
    tables = {k: v for k, v in data.items() if isinstance(v, Mapping)}
    for k, v in scalars.items():
        lines.append(f"{k} = {_toml_value(v)}")
    for name, table in tables.items():
        _dump_table(name, table, lines)
    return "\n".join(lines) + "\n"


def _dump_table(name: str, table: Mapping[str, Any], lines: list[str]) -> None:
    lines.append("")
    lines.append(f"[{name}]")
    sub = {}
    for k, v in table.items():
        if isinstance(v, Mapping):
            sub[k] = v
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in sub.items():
        _dump_table(f"{name}.{k}", v, lines)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        escaped = v.replace("\\", "\\\\").replace('"', '\\"')
        return f'"{escaped}"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def read_time_table(path: Path, source: str, key: str, columns: tuple[str, ...], start_at_zero: bool) -> Any:
    """A numeric CSV whose first column is time (header line optional), checked for ``key``.

    Needs the given columns, at least 2 finite rows and strictly increasing times (from 0 when
    ``start_at_zero``); any problem is a ConfigError naming ``source`` and ``key``.
    """
    import numpy as np

    names = ", ".join(columns)
    if not path.is_file():
        raise ConfigError(source, key, f"CSV file {str(path)!r} not found")
    try:
        data = np.loadtxt(path, delimiter=",", ndmin=2, comments="#")
    except ValueError:
        try:
            data = np.loadtxt(path, delimiter=",", ndmin=2, comments="#", skiprows=1)
        except ValueError as exc:
            raise ConfigError(source, key, f"{path}: not a numeric CSV ({exc})") from None
    if data.shape[1] != len(columns):
        raise ConfigError(source, key, f"{path}: expected {len(columns)} columns {names}, got {data.shape[1]}")
    if data.shape[0] < 2 or not np.all(np.isfinite(data)):
        raise ConfigError(source, key, f"{path}: needs at least 2 rows of finite numbers ({names})")
    if (start_at_zero and data[0, 0] != 0.0) or np.any(np.diff(data[:, 0]) <= 0):
        start = "start at 0 and " if start_at_zero else ""
        raise ConfigError(source, key, f"{path}: times must {start}increase strictly")
    return data
