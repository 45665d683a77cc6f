"""A task as a state's YAML declares it: ``{type: com, weight: ..., completion: {...}}``.

Built strictly at load time: ``type`` is looked up in the task-type registry (a service of the
:class:`~fsm_balance.config.strict.NameContext`) and the rest is built into that type's frozen
``Config`` dataclass, so a misspelt task key fails with its file:line before anything runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from fsm_balance.config.strict import NameContext, build
from fsm_balance.config.yaml_io import MarkedMap
from fsm_balance.errors import ConfigError, Mark, MissingKeyError, TypeMismatchError, UnknownNameError
from fsm_balance.fsm.criteria import CompletionConfig


@dataclass(frozen=True)
class TaskSpec:
    type: str
    config: Any  # the task type's Config dataclass
    completion: CompletionConfig | None = None

    @classmethod
    def __build__(cls, value: Any, *, mark: Mark, path: str, ctx: NameContext) -> TaskSpec:
        if not isinstance(value, dict):
            raise TypeMismatchError("a task is a mapping with a 'type'", mark=mark, path=path)
        where = value.mark_of if isinstance(value, MarkedMap) else (lambda _k: mark)
        if "type" not in value:
            raise MissingKeyError("missing required key 'type'", mark=mark, path=f"{path}.type")
        registry = ctx.services.get("tasks")
        type_name = value["type"]
        if registry is None:
            raise TypeMismatchError("no task registry available to build tasks", mark=mark, path=path)
        if not isinstance(type_name, str) or type_name not in registry:
            raise UnknownNameError("task type", str(type_name), registry.names(), mark=where("type"), path=f"{path}.type")
        rest = MarkedMap(mark=value.mark if isinstance(value, MarkedMap) else mark)
        for k, v in value.items():
            if k not in ("type", "completion"):
                rest[k] = v
                rest.key_marks[k] = where(k)
        task_cls = registry.get(type_name)
        config = build(task_cls.Config, rest, mark=rest.mark, path=path, ctx=ctx)
        dims = task_cls.dimension(config) if hasattr(task_cls, "dimension") else None
        dim_weight = getattr(config, "dim_weight", None)
        if dims is not None and isinstance(dim_weight, tuple) and len(dim_weight) != dims:
            raise ConfigError(f"dimWeight has {len(dim_weight)} entries; a '{type_name}' task has {dims} rows (or give one number)",
                              mark=where("dimWeight"), path=f"{path}.dimWeight")
        completion = None
        if "completion" in value:
            completion = build(CompletionConfig, value["completion"], mark=where("completion"), path=f"{path}.completion", ctx=ctx)
        return cls(type_name, config, completion)
