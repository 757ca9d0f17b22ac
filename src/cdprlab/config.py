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
import re
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from cdprlab.errors import ConfigError

T = TypeVar("T")


MAX_FILE_BYTES = 16 * 2**20  # a configuration or table file larger than this is not one
MAX_INT = 2**63 - 1  # integers beyond int64 are not a count, a seed or a size cdprlab can use


def read_text(path: Path, source: str = "", key: str = "", max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of a file, or a ConfigError naming ``path`` (missing, a folder, unreadable,
    too large, not UTF-8: with the line of the first bad byte, never the content)."""
    where = (source, key) if source else (str(path), key)
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise ConfigError(*where, f"{path}: file not found" if source else "file not found") from None
    except IsADirectoryError:
        raise ConfigError(*where, f"{path}: is a folder, not a file" if source else "is a folder, not a file") from None
    except OSError as exc:
        text = f"cannot read ({exc.strerror or type(exc).__name__})"
        raise ConfigError(*where, f"{path}: {text}" if source else text) from None
    if len(data) > max_bytes:
        text = f"larger than {max_bytes // 2**20} MiB; not a file cdprlab reads"
        raise ConfigError(*where, f"{path}: {text}" if source else text) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        text = f"not UTF-8 text (byte {exc.start} on line {line})"
        raise ConfigError(*where, f"{path}: {text}" if source else text) from None


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; every problem (missing, unreadable, not UTF-8, bad syntax, nested too deeply,
    an integer beyond 64 bits) becomes a ConfigError naming the file."""
    text = read_text(path)
    data = loads_toml(text, str(path))
    return data


def loads_toml(text: str, source: str) -> dict[str, Any]:
    """Parse TOML text from ``source``; errors name the line, never echo it."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        # tomllib's message names the line and column and never quotes the text
        raise ConfigError(source, "", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(source, "", "not valid TOML for cdprlab: values nested too deeply") from None
    check_plain(data, source, "")
    return data


def check_plain(value: Any, source: str, key: str, depth: int = 0) -> None:
    """Refuse integers beyond 64 bits and nesting deeper than 32 levels anywhere in a parsed value."""
    if depth > 32:
        raise ConfigError(source, key, "nested more than 32 levels deep")
    if isinstance(value, bool):
        return
    if isinstance(value, int):
        if abs(value) > MAX_INT:
            raise ConfigError(source, key, f"an integer of {len(str(abs(value)))} digits is out of range (|n| < 2^63)")
    elif isinstance(value, dict):
        for k, v in value.items():
            check_plain(v, source, _join(key, str(k)), depth + 1)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            check_plain(v, source, f"{key}[{i}]", depth + 1)


def show(value: Any, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters, for messages (a long value is not echoed whole)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def require_numbers(value: Any, source: str, key: str) -> None:
    """A number or (nested) lists of numbers: a bool or a string is not a number."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, list | tuple):
            stack.extend(v)
        elif isinstance(v, bool) or not isinstance(v, int | float):
            raise ConfigError(source, key, f"expected numbers, got {show(v)}")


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
        raise ConfigError(source, key, f"expected a number, got {show(value)}")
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
            raise ConfigError(source, key, f"expected an integer, got {show(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(source, key, f"expected true or false, got {show(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(source, key, f"expected a string, got {show(value)}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(source, key, f"expected a list, got {show(value)}")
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
        raise ConfigError(source, prefix, f"expected a table, got {show(data)}")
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
        if f.default == math.inf and type(data[name]) is float and data[name] == math.inf:
            kwargs[name] = math.inf  # "no limit": a default of inf, as to_mapping writes it into resolved files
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
    text = read_text(path, source, key, max_bytes=64 * 2**20)
    rows: list[list[float]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        try:
            row = [float(cell) for cell in body.split(",")]
        except ValueError:
            if not rows and number == 1:
                continue  # a header line
            # the line itself is not echoed: the file may be anything (a system file named by mistake)
            raise ConfigError(source, key, f"{path}: line {number} is not a comma-separated row of numbers") from None
        if rows and len(row) != len(rows[0]):
            raise ConfigError(source, key, f"{path}: line {number} has {len(row)} values, earlier lines {len(rows[0])}")
        rows.append(row)
    if not rows:
        raise ConfigError(source, key, f"{path}: needs at least 2 rows of finite numbers ({names})")
    data = np.array(rows, dtype=float)
    if data.shape[1] != len(columns):
        raise ConfigError(source, key, f"{path}: expected {len(columns)} columns {names}, got {data.shape[1]}")
    if data.shape[0] < 2 or not np.all(np.isfinite(data)):
        raise ConfigError(source, key, f"{path}: needs at least 2 rows of finite numbers ({names})")
    if (start_at_zero and data[0, 0] != 0.0) or np.any(np.diff(data[:, 0]) <= 0):
        start = "start at 0 and " if start_at_zero else ""
        raise ConfigError(source, key, f"{path}: times must {start}increase strictly")
    return data


def preset_summary(path: Path) -> str:
    """The leading comment block of a preset file, up to its first full stop (what the listings print)."""
    words = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        words.append(line.lstrip("# ").strip())
    text = " ".join(w for w in words if w)
    end = re.search(r"\.\s+(?=[A-Z])", text)  # not at "eqs. 29"
    return text if end is None else text[: end.start() + 1]
