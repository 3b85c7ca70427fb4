"""Typed, validated configuration from YAML, failing at startup with the offending key's name.

A schema is a dataclass whose fields carry ``metadata={"help": ..., "check": callable}``; nested
dataclasses are nested mappings. ``load_config(cls, mapping)`` rejects unknown keys, wrong types
and failed checks with ``ConfigError("<file>: <dotted.key>: <reason>")``.
"""
from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path

import yaml


class ConfigError(ValueError):
    pass


def field(default, help: str, check=None, **kwargs):  # noqa: A002 - mirrors dataclasses.field
    """A config field with its description and optional check (returns an error string or None)."""
    meta = {"help": help, "check": check}
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta,
                                 **kwargs)
    if dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=lambda: dataclasses.replace(default),
                                 metadata=meta, **kwargs)
    return dataclasses.field(default=default, metadata=meta, **kwargs)


def positive(x):
    return None if x > 0 else "must be > 0"


def non_negative(x):
    return None if x >= 0 else "must be >= 0"


def non_positive(x):
    return None if x <= 0 else "must be <= 0"


def one_of(*choices):
    return lambda x: None if x in choices else f"must be one of {list(choices)}"


def in_range(lo, hi):
    return lambda x: None if lo <= x <= hi else f"must be within [{lo}, {hi}]"


def _coerce(value, annotation, key: str):
    origin = typing.get_origin(annotation)
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        return float(value)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        return value
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        (item,) = typing.get_args(annotation)[:1] or (object,)
        return [_coerce(v, item, f"{key}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: expected a mapping, got {value!r}")
        _, item = typing.get_args(annotation)
        return {k: _coerce(v, item, f"{key}.{k}") for k, v in value.items()}
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(value, arg, key)
            except ConfigError as error:
                errors.append(str(error))
        raise ConfigError(errors[0] if errors else f"{key}: bad value {value!r}")
    if dataclasses.is_dataclass(annotation):
        return load_config(annotation, value, prefix=key + ".")
    if annotation is object or annotation is typing.Any:
        return value
    raise ConfigError(f"{key}: unsupported schema type {annotation}")


def load_config(cls, mapping: dict | None, *, prefix: str = "", source: str = ""):
    """Build dataclass ``cls`` from ``mapping``; every error names its dotted key."""
    try:
        mapping = {} if mapping is None else mapping
        if not isinstance(mapping, dict):
            raise ConfigError(f"{prefix.rstrip('.') or '<root>'}: expected a mapping, got {mapping!r}")
        hints = typing.get_type_hints(cls)
        fields = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(mapping) - set(fields))
        if unknown:
            raise ConfigError(f"{prefix}{unknown[0]}: unknown key; known keys: {sorted(fields)}")
        values = {}
        for name, f in fields.items():
            key = prefix + name
            if name in mapping:
                values[name] = _coerce(mapping[name], hints[name], key)
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{key}: required key missing")
            else:
                continue
            check = f.metadata.get("check") if f.metadata else None
            if check is not None:
                problem = check(values[name])
                if problem:
                    raise ConfigError(f"{key}: {problem} (got {values[name]!r})")
        instance = cls(**values)
        validate = getattr(instance, "validate", None)
        if validate is not None:
            problem = validate()
            if problem:
                raise ConfigError(f"{prefix}{problem}")
        return instance
    except ConfigError as error:
        if source and not str(error).startswith(source):
            raise ConfigError(f"{source}: {error}") from None
        raise


def load_config_file(cls, path: Path, section: str | None = None, overrides: dict | None = None):
    """Load ``cls`` from a YAML file (optionally one top-level ``section``), then ``overrides``."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as error:
        raise ConfigError(f"{path}: not valid YAML: {error}") from None
    if section is not None:
        if section not in data:
            raise ConfigError(f"{path}: top-level section '{section}' missing")
        data = data[section]
    if overrides:
        data = deep_merge(data, overrides)
    return load_config(cls, data, source=str(path))


def deep_merge(base: dict, extra: dict) -> dict:
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def describe(cls, prefix: str = "") -> list[tuple[str, str, str]]:
    """(dotted key, type, help) for every field: for --help texts and docs."""
    rows = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            rows.extend(describe(hints[f.name], prefix + f.name + "."))
        else:
            rows.append((prefix + f.name, getattr(hints[f.name], "__name__", str(hints[f.name])),
                         (f.metadata or {}).get("help", "")))
    return rows
