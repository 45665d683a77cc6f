"""A JSON Schema (draft 2020-12) of scenario files, generated from the loader's own dataclasses.

``fsm-balance schema`` prints it; editors read it through ``yaml-language-server`` (the
``# yaml-language-server: $schema=...`` first line of every shipped config). There is no
hand-written copy: every section is walked from the frozen dataclasses :func:`~fsm_balance.config.strict.build`
uses, with the same YAML keys (``key(...)`` metadata), the same required keys, the same
enumerations (``Literal`` types, ``ref(...)`` names the context knows: state types, task types,
robots, transition types and, with a robot, its surfaces, bodies and joints), the same sign rules
(``positive`` → ``exclusiveMinimum: 0``, ``non_negative`` → ``minimum: 0``), and the field
comments (units) as descriptions.

A state's keys depend on its ``base``: for each registered state type an ``if base == T then
T's keys`` branch; a state whose base is another YAML state gets "the keys of some state type"
(the schema cannot follow the chain). Tasks dispatch on ``type`` the same way. The loader stays
the judge of what the schema cannot say: transition state names, ``base:`` cycles, cross-field rules.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

from fsm_balance.config.field_docs import class_doc, field_comments
from fsm_balance.config.strict import NameContext, non_negative, positive, yaml_key
from fsm_balance.plugins import Registry

DRAFT = "https://json-schema.org/draft/2020-12/schema"
JsonSchema = dict[str, Any]

_SIGN_RULES: dict[Any, JsonSchema] = {positive: {"exclusiveMinimum": 0}, non_negative: {"minimum": 0}}


class SchemaWriter:
    """Turns types into schemas, collecting dataclasses under ``$defs`` (one entry per class)."""

    def __init__(self, ctx: NameContext, tasks: Registry | None = None, *, partial: bool = False,
                 defs: dict[str, JsonSchema] | None = None) -> None:
        self.ctx = ctx
        self.tasks = tasks
        self.partial = partial  # no key is required (sections deep-merged over a complete scenario)
        self.defs: dict[str, JsonSchema] = {} if defs is None else defs
        self._names: dict[type, str] = {}
        self._prefix = "Partial" if partial else ""

    # -- types -------------------------------------------------------------------------------
    def of(self, tp: Any) -> JsonSchema:
        origin = get_origin(tp)
        if tp is Any or tp is object:
            return {}
        if getattr(tp, "__name__", "") == "TaskSpec" and hasattr(tp, "__build__"):
            return self.task_spec()
        if dataclasses.is_dataclass(tp):
            return {"$ref": f"#/$defs/{self.dataclass_name(tp)}"}
        if origin in (Union, types.UnionType):
            args = [a for a in get_args(tp) if a is not type(None)]
            branches = [self.of(a) for a in args]
            if len(args) < len(get_args(tp)):
                branches.append({"type": "null"})
            return branches[0] if len(branches) == 1 else {"anyOf": branches}
        if origin is Literal:
            return {"enum": list(get_args(tp))}
        simple = {bool: "boolean", int: "integer", float: "number", str: "string"}
        if tp in simple:
            return {"type": simple[tp]}
        if origin in (tuple, list):
            args = get_args(tp)
            if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
                return {"type": "array", "prefixItems": [self.of(a) for a in args], "minItems": len(args), "maxItems": len(args)}
            return {"type": "array", "items": self.of(args[0])}
        if origin in (dict, Mapping):
            _k, v = get_args(tp)
            return {"type": "object", "additionalProperties": self.of(v)}
        return {}

    def dataclass_name(self, cls: type) -> str:
        if cls in self._names:
            return self._names[cls]
        stem = self._prefix + cls.__name__
        name, n = stem, 2
        while name in self.defs:
            name, n = f"{stem}{n}", n + 1
        self._names[cls] = name
        self.defs[name] = {}  # placeholder: recursion-safe
        self.defs[name] = self.object_of(cls)
        return name

    def object_of(self, cls: type, *, extra: Mapping[str, JsonSchema] | None = None, required: bool = True) -> JsonSchema:
        """A dataclass as a closed object (unknown keys are errors, as in the loader)."""
        hints = get_type_hints(cls)
        comments = field_comments(cls)
        props: dict[str, JsonSchema] = dict(extra or {})
        needed: list[str] = []
        for f in dataclasses.fields(cls):
            if not f.init:
                continue
            k = yaml_key(f)
            props[k] = self.field(f, hints[f.name], comments.get(f.name, ""))
            if required and not self.partial and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                needed.append(k)
        out: JsonSchema = {"type": "object", "properties": props, "additionalProperties": False}
        if needed:
            out["required"] = needed
        doc = class_doc(cls)
        if doc:
            out["description"] = doc
        return out

    def field(self, f: dataclasses.Field, tp: Any, comment: str) -> JsonSchema:
        schema = self.of(tp)
        kind = f.metadata.get("ref")
        if kind is not None and self.ctx.knows(kind):
            schema = _with_names(schema, sorted(self.ctx.names[kind]))
        kkind = f.metadata.get("ref_keys")
        if kkind is not None and self.ctx.knows(kkind) and schema.get("type") == "object":
            schema = {**schema, "propertyNames": {"enum": sorted(self.ctx.names[kkind])}}
        fn = f.metadata.get("check")
        rule = _SIGN_RULES.get(fn, getattr(fn, "json_schema", None))  # a check may say its schema bound itself
        if rule is not None:
            schema = _with_bound(schema, rule)
        if f.default is not dataclasses.MISSING and _plain(f.default):
            schema = {**schema, "default": _plain_value(f.default)}
        if comment:
            schema = {**schema, "description": comment}
        return schema

    # -- tasks ---------------------------------------------------------------------------------
    def task_spec(self) -> JsonSchema:
        """``{type: <task type>, completion: {...}, <that type's keys>}``, dispatched on ``type``."""
        name = self._prefix + "TaskSpec"
        if name not in self.defs:
            self.defs[name] = {}
            self.defs[name] = self._dispatch("type", self._task_types(), "task type")
        return {"$ref": f"#/$defs/{name}"}

    def _task_types(self) -> dict[str, JsonSchema]:
        from fsm_balance.fsm.criteria import CompletionConfig

        if self.tasks is None:
            return {}
        completion = {"completion": self.of(CompletionConfig)}
        return {name: self.object_of(self.tasks.get(name).Config, extra={"type": {"const": name}, **completion})
                for name in self.tasks.names()}

    def _dispatch(self, key_name: str, branches: Mapping[str, JsonSchema], what: str) -> JsonSchema:
        """One ``if key == T then T's schema`` per branch (an editor reports the key that is wrong,
        not "matches none of N alternatives")."""
        names = sorted(branches)
        out: JsonSchema = {"type": "object", "required": [] if self.partial else [key_name],
                           "properties": {key_name: {"enum": names, "description": f"the {what}"}}}
        out["allOf"] = [{"if": {"properties": {key_name: {"const": n}}, "required": [key_name]}, "then": branches[n]} for n in names]
        return out


def _with_names(schema: JsonSchema, names: list[str]) -> JsonSchema:
    if schema.get("type") == "string":
        return {**schema, "enum": names}
    if schema.get("type") == "array" and "items" in schema:
        return {**schema, "items": _with_names(schema["items"], names)}
    if "anyOf" in schema:
        return {**schema, "anyOf": [_with_names(s, names) for s in schema["anyOf"]]}
    return schema


def _with_bound(schema: JsonSchema, rule: JsonSchema) -> JsonSchema:
    if schema.get("type") in ("number", "integer"):
        return {**schema, **rule}
    if "anyOf" in schema:
        return {**schema, "anyOf": [_with_bound(s, rule) for s in schema["anyOf"]]}
    if schema.get("type") == "array":
        if "prefixItems" in schema:
            return {**schema, "prefixItems": [_with_bound(s, rule) for s in schema["prefixItems"]]}
        return {**schema, "items": _with_bound(schema["items"], rule)}
    return schema


def _plain(value: Any) -> bool:
    return isinstance(value, (bool, int, float, str)) or (isinstance(value, tuple) and all(isinstance(v, (int, float, str)) for v in value))


def _plain_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value
