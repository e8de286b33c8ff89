"""Typed, frozen experiment configs: strict (de)serialisation, dotted overrides, field docs.

Every experiment config is a frozen dataclass whose fields each carry a docstring (a string
literal right after the field, which tyro also shows in ``--help``) and whose defaults are
the thesis settings. This module turns such configs into JSON and back without ever
accepting an unknown key: ``config_from_dict`` and ``replace_fields`` raise a
:class:`~trmbrl.errors.ConfigError` that names the bad key, suggests the closest valid one
and lists all valid keys (the safe-control-gym ``learing_rate`` anti-example, STYLE §9).
"""

from __future__ import annotations

import ast
import dataclasses
import difflib
import inspect
import textwrap
import typing
from functools import cache
from typing import Any

from trmbrl.errors import ConfigError


def unknown_key_error(key: str, valid: typing.Iterable[str], where: str) -> ConfigError:
    """Build the error for an unknown ``key`` in ``where``, with a suggestion and all valid keys."""
    valid = sorted(valid)
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    return ConfigError(f"unknown key {key!r} in {where}.{hint} Valid keys: {', '.join(valid)}")


def check_config_class(cls: type) -> None:
    """Raise unless ``cls`` is a frozen dataclass (what every experiment config must be)."""
    if not (dataclasses.is_dataclass(cls) and isinstance(cls, type)):
        raise ConfigError(f"{cls!r} is not a dataclass type")
    if not cls.__dataclass_params__.frozen:
        raise ConfigError(f"config class {cls.__name__} must be @dataclass(frozen=True)")


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _is_config(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


_MISSING = object()


def same_config(stored: Any, current: Any, defaults: Any = _MISSING) -> bool:
    """Whether a config written earlier (``stored``, a JSON dict) is the ``current`` one.

    A field added to the config classes since ``stored`` was written is absent from it; it
    counts as equal when its current value is the field's default (``defaults``, the
    config class's defaults as a dict), because a new field's default keeps the old
    behaviour. So upgrading trmbrl does not orphan a sweep; any other difference does.
    """
    if isinstance(stored, dict) and isinstance(current, dict):
        d = defaults if isinstance(defaults, dict) else {}
        for key, value in current.items():
            if key in stored:
                if not same_config(stored[key], value, d.get(key, _MISSING)):
                    return False
            elif key not in d or d[key] != value:
                return False
        return all(key in current for key in stored)
    return stored == current


def config_to_dict(config: Any) -> dict[str, Any]:
    """Return a JSON-ready dict of a (possibly nested) config; tuples become lists."""

    def convert(value: Any) -> Any:
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            return {f.name: convert(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, (tuple, list)):
            return [convert(v) for v in value]
        if isinstance(value, dict):
            return {str(k): convert(v) for k, v in value.items()}
        if hasattr(value, "item") and getattr(value, "shape", None) == ():
            return value.item()  # NumPy scalars
        return value

    return convert(config)


def _coerce(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if _is_config(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{where} must be a mapping for {tp.__name__}, got {value!r}")
        return config_from_dict(tp, value, where=where)
    if origin is tuple and isinstance(value, list):
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, where) for v in value)
        return tuple(_coerce(a, v, where) for a, v in zip(args, value, strict=True))
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)  # JSON writes 1.0 as 1 in some tools
    return value


def config_from_dict(cls: type, data: dict[str, Any], *, where: str | None = None) -> Any:
    """Build ``cls`` from a dict (e.g. a loaded config.json), rejecting unknown keys.

    Missing keys take their defaults; nested dataclass fields are built recursively.

    Raises:
        ConfigError: ``data`` holds a key that is not a field of ``cls`` (the message lists
            the valid keys), or the config's own validation rejects a value.
    """
    check_config_class(cls)
    where = where or cls.__name__
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in names:
            raise unknown_key_error(key, names, where)
    hints = _hints(cls)
    kwargs = {k: _coerce(hints[k], v, f"{where}.{k}") for k, v in data.items()}
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ConfigError(f"cannot build {where}: {exc}") from exc


def replace_fields(config: Any, overrides: dict[str, Any]) -> Any:
    """Return a copy of ``config`` with dotted keys replaced, e.g. ``{"planner.horizon": 5}``.

    Keys may use dashes or underscores (``n-trials`` == ``n_trials``), as on the command line.

    Raises:
        ConfigError: A key (or a part of a dotted key) is not a field; the message lists
            the valid keys at that level.
    """
    nested: dict[str, dict[str, Any]] = {}
    flat: dict[str, Any] = {}
    names = {f.name for f in dataclasses.fields(config) if f.init}
    for key, value in overrides.items():
        head, _, rest = key.replace("-", "_").partition(".")
        if head not in names:
            raise unknown_key_error(head, names, type(config).__name__)
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            flat[head] = value
    for head, sub in nested.items():
        flat[head] = replace_fields(getattr(config, head), sub)
    return dataclasses.replace(config, **flat)


def flat_keys(cls: type, prefix: str = "") -> list[str]:
    """Return all settable dotted field names of ``cls`` (nested configs expanded)."""
    keys: list[str] = []
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if _is_config(hints[f.name]):
            keys += flat_keys(hints[f.name], f"{prefix}{f.name}.")
        else:
            keys.append(prefix + f.name)
    return keys


def field_docs(cls: type) -> dict[str, str]:
    """Return ``{field: docstring}`` from the string literal that follows each field.

    Fields without such a docstring are missing from the result, which lets a test check
    that every config field is documented. Inherited fields are looked up in their class.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass) or klass is object:
            continue
        try:
            source = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        body = ast.parse(source).body[0].body
        for stmt, nxt in zip(body, body[1:] + [None]):
            if (
                isinstance(stmt, ast.AnnAssign)
                and isinstance(stmt.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                docs[stmt.target.id] = inspect.cleandoc(nxt.value.value)
    return docs


def undocumented_fields(cls: type, prefix: str = "") -> list[str]:
    """Return the dotted names of fields (nested configs included) that lack a docstring."""
    docs = field_docs(cls)
    hints = _hints(cls)
    missing: list[str] = []
    for f in dataclasses.fields(cls):
        if f.name not in docs:
            missing.append(prefix + f.name)
        if _is_config(hints[f.name]):
            missing += undocumented_fields(hints[f.name], f"{prefix}{f.name}.")
    return missing
