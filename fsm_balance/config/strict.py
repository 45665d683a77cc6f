"""Strict building of frozen dataclasses from marked YAML trees.

Every configuration section of fsm_balance is a frozen dataclass. :func:`build` turns a
:class:`~fsm_balance.config.yaml_io.MarkedMap` into one, refusing unknown keys (with a "did
you mean"), missing required keys, wrong types and unknown names, each error carrying the
YAML file:line and the dotted key path.

Field metadata (use the helpers below):
- ``key("dimWeight")``: the YAML spelling when it is not the Python field name;
- ``ref("surface")``: the value (or each item) must be a known name of that kind, looked up
  in the :class:`NameContext` (skipped when the context does not know the kind);
- ``check(fn)``: ``fn(value) -> str | None`` returns an error message for bad values.
A dataclass may define ``__check__(self) -> list[tuple[str, str]]`` returning
``(field, message)`` pairs for cross-field rules, and a type may define a classmethod
``__build__(value, *, mark, path, ctx)`` to build itself (e.g. dispatch on a ``type`` key).
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

from fsm_balance.config.yaml_io import MarkedList, MarkedMap, to_plain
from fsm_balance.errors import (
    ConfigError,
    Mark,
    MissingKeyError,
    TypeMismatchError,
    UnknownKeyError,
    UnknownNameError,
    options_text,
)

Vec3 = tuple[float, float, float]
ScalarOrVec3 = Union[float, Vec3]


@dataclass
class NameContext:
    """The names a configuration may refer to, by kind ("surface", "body", "state", ...)."""

    names: dict[str, Collection[str]] = field(default_factory=dict)
    services: dict[str, Any] = field(default_factory=dict)  # e.g. the task-type registry

    def knows(self, kind: str) -> bool:
        return kind in self.names

    def with_names(self, **kinds: Collection[str]) -> NameContext:
        merged = dict(self.names)
        merged.update(kinds)
        return NameContext(merged, dict(self.services))


def key(name: str, **more: Any) -> dict[str, Any]:
    """Field metadata: the YAML key is ``name``."""
    return {"key": name, **more}


def ref(kind: str, **more: Any) -> dict[str, Any]:
    """Field metadata: the value names an existing ``kind`` (checked against the context)."""
    return {"ref": kind, **more}


def ref_keys(kind: str, **more: Any) -> dict[str, Any]:
    """Field metadata: the keys of this mapping name existing ``kind`` (e.g. joints)."""
    return {"ref_keys": kind, **more}


def check(fn: Callable[[Any], str | None], **more: Any) -> dict[str, Any]:
    """Field metadata: ``fn(value)`` returns a message when the value is invalid."""
    return {"check": fn, **more}


def positive(value: Any) -> str | None:
    vals = value if isinstance(value, tuple) else (value,)
    return None if all(v > 0 for v in vals) else "must be > 0"


def non_negative(value: Any) -> str | None:
    vals = value if isinstance(value, tuple) else (value,)
    return None if all(v >= 0 for v in vals) else "must be >= 0"


def yaml_key(f: dataclasses.Field) -> str:
    return f.metadata.get("key", f.name)


def _type_name(tp: Any) -> str:
    origin = get_origin(tp)
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true/false"
    if tp is str:
        return "a string"
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in get_args(tp) if a is not type(None))
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_type_name(args[0])}"
        if all(a is float for a in args):
            return f"a list of {len(args)} numbers"
        return f"a list of {len(args)} items"
    if origin is list:
        return f"a list of {_type_name(get_args(tp)[0])}"
    if origin in (dict, Mapping):
        return "a mapping"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return getattr(tp, "__name__", str(tp))


def _describe(value: Any) -> str:
    return f"{to_plain(value)!r} ({type(value).__name__})"


def build(tp: Any, value: Any, *, mark: Mark, path: str, ctx: NameContext | None = None) -> Any:
    """Build ``value`` (a marked YAML tree) into type ``tp`` strictly; see the module doc."""
    ctx = ctx or NameContext()
    origin = get_origin(tp)
    if tp is Any or tp is object:
        return to_plain(value)
    custom = getattr(tp, "__build__", None)
    if custom is not None:
        return custom(value, mark=mark, path=path, ctx=ctx)
    if dataclasses.is_dataclass(tp):
        return _build_dataclass(tp, value, mark=mark, path=path, ctx=ctx)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        errors: list[tuple[Any, ConfigError]] = []
        for arg in (a for a in args if a is not type(None)):
            try:
                return build(arg, value, mark=mark, path=path, ctx=ctx)
            except ConfigError as exc:
                errors.append((arg, exc))
        same_shape = [exc for arg, exc in errors if _shape(arg) == _shape_of(value)]
        if len(same_shape) == 1 and not isinstance(same_shape[0], TypeMismatchError):
            raise same_shape[0]
        raise TypeMismatchError(f"expected {_type_name(tp)}, got {_describe(value)}", mark=mark, path=path)
    if origin is Literal:
        options = get_args(tp)
        if value in options and not isinstance(value, bool):
            return value
        raise UnknownNameError("value", str(value), [str(o) for o in options], mark=mark, path=path)
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise TypeMismatchError(f"expected true/false, got {_describe(value)}", mark=mark, path=path)
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(float(value)):
                raise TypeMismatchError(f"expected a finite number, got {value}", mark=mark, path=path)
            return float(value)
        raise TypeMismatchError(f"expected a number, got {_describe(value)}", mark=mark, path=path)
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise TypeMismatchError(f"expected an integer, got {_describe(value)}", mark=mark, path=path)
    if tp is str:
        if isinstance(value, str):
            return value
        raise TypeMismatchError(f"expected a string, got {_describe(value)}", mark=mark, path=path)
    if origin in (list, tuple):
        if not isinstance(value, list):
            raise TypeMismatchError(f"expected {_type_name(tp)}, got {_describe(value)}", mark=mark, path=path)
        args = get_args(tp)
        if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
            if len(value) != len(args):
                raise TypeMismatchError(
                    f"expected {_type_name(tp)}, got {len(value)} items", mark=mark, path=path
                )
            item_types = list(args)
        else:
            item_types = [args[0]] * len(value)
        items = [
            build(t, v, mark=_item_mark(value, i, mark), path=f"{path}[{i}]", ctx=ctx)
            for i, (t, v) in enumerate(zip(item_types, value))
        ]
        return tuple(items) if origin is tuple else items
    if origin in (dict, Mapping):
        if not isinstance(value, dict):
            raise TypeMismatchError(f"expected a mapping, got {_describe(value)}", mark=mark, path=path)
        key_tp, val_tp = get_args(tp)
        out = {}
        for k, v in value.items():
            kmark = value.mark_of(k) if isinstance(value, MarkedMap) else mark
            bk = build(key_tp, k, mark=kmark, path=f"{path}.{k}" if path else str(k), ctx=ctx)
            out[bk] = build(val_tp, v, mark=kmark, path=f"{path}.{k}" if path else str(k), ctx=ctx)
        return types.MappingProxyType(out) if origin is Mapping else out
    raise ConfigError(f"internal: no builder for type {tp!r}", mark=mark, path=path)


def _shape(tp: Any) -> str:
    origin = get_origin(tp)
    if dataclasses.is_dataclass(tp) or origin in (dict, Mapping):
        return "map"
    if origin in (list, tuple):
        return "list"
    return "scalar"


def _shape_of(value: Any) -> str:
    return "map" if isinstance(value, dict) else "list" if isinstance(value, list) else "scalar"


def _item_mark(value: Any, index: int, default: Mark) -> Mark:
    return value.mark_of(index) if isinstance(value, MarkedList) else default


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = get_type_hints(cls, include_extras=False)
    return _HINTS[cls]


def _build_dataclass(cls: type, value: Any, *, mark: Mark, path: str, ctx: NameContext) -> Any:
    if value is None:
        value = MarkedMap(mark=mark)
    if not isinstance(value, dict):
        raise TypeMismatchError(f"expected a mapping, got {_describe(value)}", mark=mark, path=path)
    fields = [f for f in dataclasses.fields(cls) if f.init]
    by_key = {yaml_key(f): f for f in fields}
    hints = _hints(cls)
    where = value.mark_of if isinstance(value, MarkedMap) else (lambda _k: mark)
    for k in value:
        if k not in by_key:
            raise UnknownKeyError(
                f"unknown key '{k}'; {options_text(str(k), by_key)}", mark=where(k), path=_join(path, k)
            )
    kwargs: dict[str, Any] = {}
    for ykey, f in by_key.items():
        sub = _join(path, ykey)
        if ykey not in value:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise MissingKeyError(f"missing required key '{ykey}'", mark=mark, path=sub)
            continue
        built = build(hints[f.name], value[ykey], mark=where(ykey), path=sub, ctx=ctx)
        _check_field(f, built, value[ykey], mark=where(ykey), path=sub, ctx=ctx)
        kwargs[f.name] = built
    try:
        obj = cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(str(exc), mark=mark, path=path) from None
    cross = getattr(obj, "__check__", None)
    if cross is not None:
        for fname, message in cross():
            f = next((g for g in fields if g.name == fname), None)
            ykey = yaml_key(f) if f is not None else fname
            raise ConfigError(message, mark=where(ykey) if ykey in value else mark, path=_join(path, ykey))
    return obj


def _check_field(f: dataclasses.Field, built: Any, raw: Any, *, mark: Mark, path: str, ctx: NameContext) -> None:
    kkind = f.metadata.get("ref_keys")
    if kkind is not None and ctx.knows(kkind) and isinstance(built, Mapping):
        for k in built:
            if k not in ctx.names[kkind]:
                kmark = raw.mark_of(k) if isinstance(raw, MarkedMap) else mark
                raise UnknownNameError(kkind, str(k), ctx.names[kkind], mark=kmark, path=f"{path}.{k}")
    kind = f.metadata.get("ref")
    if kind is not None and ctx.knows(kind):
        options = ctx.names[kind]
        values = built if isinstance(built, (list, tuple)) else [built]
        for v in values:
            if v is not None and v not in options:
                raise UnknownNameError(kind, str(v), options, mark=mark, path=path)
    fn = f.metadata.get("check")
    if fn is not None and built is not None:
        message = fn(built)
        if message:
            raise ConfigError(f"{to_plain(built)!r} {message}", mark=mark, path=path)


def _join(path: str, k: Any) -> str:
    return f"{path}.{k}" if path else str(k)


def defaults(cls: type) -> Any:
    """An instance of ``cls`` built from an empty mapping (all defaults)."""
    return build(cls, MarkedMap(), mark=Mark("<defaults>", 0), path="")


def as_vector(value: float | tuple[float, ...], n: int = 3) -> tuple[float, ...]:
    """A scalar broadcast to ``n`` components, or the tuple itself."""
    if isinstance(value, tuple):
        return value
    return (float(value),) * n


# typing helpers re-exported for schema modules
__all__ = [
    "NameContext",
    "ScalarOrVec3",
    "Vec3",
    "as_vector",
    "build",
    "check",
    "defaults",
    "key",
    "non_negative",
    "positive",
    "ref",
    "ref_keys",
    "yaml_key",
]
