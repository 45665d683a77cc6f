"""YAML with line marks: every mapping and list remembers where each of its entries came from.

mc_rtc reads YAML with the ``mc_rtc::Configuration`` object; here the tree stays plain Python
(dict/list subclasses) so it can be merged, overridden from the command line and finally
built into frozen dataclasses, while every error can still point at ``file:line``.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import yaml

from fsm_balance.errors import ConfigError, Mark


class MarkedMap(dict):
    """A YAML mapping; ``mark`` is where it starts, ``key_marks[k]`` where key ``k`` is written."""

    def __init__(self, *args: Any, mark: Mark | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.mark: Mark = mark or Mark("<config>", 0)
        self.key_marks: dict[Any, Mark] = {}

    def mark_of(self, key: Any) -> Mark:
        """Where ``key`` is written, or where the mapping starts when it is absent."""
        return self.key_marks.get(key, self.mark)

    def __deepcopy__(self, memo: dict) -> MarkedMap:
        out = MarkedMap(mark=self.mark)
        for k, v in self.items():
            out[k] = copy.deepcopy(v, memo)
        out.key_marks = dict(self.key_marks)
        return out


class MarkedList(list):
    """A YAML sequence; ``item_marks[i]`` is where item ``i`` is written."""

    def __init__(self, *args: Any, mark: Mark | None = None) -> None:
        super().__init__(*args)
        self.mark: Mark = mark or Mark("<config>", 0)
        self.item_marks: list[Mark] = []

    def mark_of(self, index: int) -> Mark:
        return self.item_marks[index] if 0 <= index < len(self.item_marks) else self.mark

    def __deepcopy__(self, memo: dict) -> MarkedList:
        out = MarkedList([copy.deepcopy(v, memo) for v in self], mark=self.mark)
        out.item_marks = list(self.item_marks)
        return out


MAX_DEPTH = 64  # nesting levels a scenario file may use (deeper: an error, not a RecursionError)
MAX_NODES = 200_000  # YAML nodes after alias expansion (a "billion laughs" file stops here, in bounded memory)
MAX_INT_DIGITS = 30  # an integer written with more digits is an error, not an OverflowError later


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as ``2e4`` (PyYAML alone reads a string),
    refuses nesting deeper than :data:`MAX_DEPTH` while composing (PyYAML's composer recurses),
    and integers longer than :data:`MAX_INT_DIGITS` digits."""

    source = "<config>"
    _depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                line = self.peek_event().start_mark.line + 1
                raise ConfigError(f"nesting deeper than {MAX_DEPTH} levels; flatten the file", mark=Mark(self.source, line))
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        digits = sum(ch.isdigit() for ch in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise ConfigError(f"an integer of {digits} digits; a number here has at most {MAX_INT_DIGITS}",
                              mark=_mark(node, self.source))
        return int(super().construct_yaml_int(node))


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
for _first in list("-+0123456789."):
    _Loader.yaml_implicit_resolvers[_first] = [
        r for r in _Loader.yaml_implicit_resolvers.get(_first, []) if r[0] != "tag:yaml.org,2002:float"
    ]
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def _mark(node: yaml.Node, source: str) -> Mark:
    return Mark(source, node.start_mark.line + 1)


class _Budget:
    """Counts the nodes built (aliases expand: the same node may be built many times)."""

    def __init__(self) -> None:
        self.nodes = 0

    def spend(self, node: yaml.Node, source: str) -> None:
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise ConfigError(f"more than {MAX_NODES} YAML nodes once aliases are expanded (an alias bomb?); "
                              "write the values out or use fewer nested aliases", mark=_mark(node, source))


def _construct(node: yaml.Node, source: str, loader: _Loader, budget: _Budget) -> Any:
    budget.spend(node, source)
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)
        out = MarkedMap(mark=_mark(node, source))
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise ConfigError("a mapping key must be a plain name or number, not a list or a mapping", mark=_mark(key_node, source))
            key = loader.construct_object(key_node, deep=True)
            if key in out:
                raise ConfigError(f"duplicate key '{key}'", mark=_mark(key_node, source))
            out[key] = _construct(value_node, source, loader, budget)
            out.key_marks[key] = _mark(key_node, source)
        return out
    if isinstance(node, yaml.SequenceNode):
        out_list = MarkedList(mark=_mark(node, source))
        for item in node.value:
            out_list.append(_construct(item, source, loader, budget))
            out_list.item_marks.append(_mark(item, source))
        return out_list
    return loader.construct_object(node, deep=True)


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text into MarkedMap/MarkedList/scalars; syntax errors become ConfigError."""
    loader = _Loader(text)
    loader.source = source
    try:
        node = loader.get_single_node()
        if node is None:
            return MarkedMap(mark=Mark(source, 1))
        return _construct(node, source, loader, _Budget())
    except yaml.MarkedYAMLError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark is not None else 0
        raise ConfigError(f"invalid YAML: {exc.problem}", mark=Mark(source, line)) from None
    except yaml.YAMLError as exc:  # e.g. a reader error (a control character)
        raise ConfigError(f"invalid YAML: {exc}", mark=Mark(source, 0)) from None
    finally:
        loader.dispose()


def load_yaml(path: str | Path) -> Any:
    """Read and parse a YAML file with line marks."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read file: {exc.strerror}", mark=Mark(str(p), 0)) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise ConfigError(f"the file is not UTF-8 text (byte 0x{data[exc.start]:02x}); save it as UTF-8",
                          mark=Mark(str(p), line)) from None
    return parse_yaml(text, str(p))


def deep_merge(base: Any, over: Any) -> Any:
    """mc_rtc's merge: maps merge recursively, scalars and lists are replaced by ``over``."""
    if isinstance(base, dict) and isinstance(over, dict):
        out = copy.deepcopy(base)
        if isinstance(over, MarkedMap) and isinstance(out, MarkedMap):
            out.mark = over.mark
        for key, value in over.items():
            if key in out and isinstance(out[key], dict) and isinstance(value, dict):
                out[key] = deep_merge(out[key], value)
            else:
                out[key] = copy.deepcopy(value)
            if isinstance(out, MarkedMap):
                out.key_marks[key] = over.mark_of(key) if isinstance(over, MarkedMap) else out.mark
        return out
    return copy.deepcopy(over)


def to_plain(value: Any) -> Any:
    """Strip marks: plain dict/list/scalars (for summaries, logs and hashing)."""
    if isinstance(value, dict):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [to_plain(v) for v in value]
    return value


def apply_override(tree: MarkedMap, assignment: str) -> None:
    """Apply ``--set dotted.path=value`` (value parsed as YAML) to ``tree`` in place.

    Intermediate maps are created; list items are addressed by integer index.
    """
    if "=" not in assignment:
        raise ConfigError(f"--set expects dotted.path=value, got '{assignment}'", mark=Mark("--set", 0))
    dotted, raw = assignment.split("=", 1)
    mark = Mark(f"--set {assignment}", 0)
    keys = [k for k in dotted.strip().split(".")]
    if not dotted.strip() or any(not k for k in keys):
        raise ConfigError(f"--set has an empty key in '{dotted}'", mark=mark)
    value = parse_yaml(raw, f"--set {assignment}") if raw.strip() else None
    _stamp(value, mark)
    node: Any = tree
    for depth, key in enumerate(keys):
        last = depth == len(keys) - 1
        here = ".".join(keys[: depth + 1])
        if isinstance(node, list):
            if not key.lstrip("-").isdigit() or not -len(node) <= int(key) < len(node):
                raise ConfigError(f"'{key}' is not an index of this list (length {len(node)})", mark=mark, path=here)
            if last:
                node[int(key)] = value
            else:
                node = node[int(key)]
        elif isinstance(node, dict):
            if last:
                old_value = node.get(key)
                both_maps = isinstance(old_value, dict) and isinstance(value, dict)
                node[key] = deep_merge(old_value, value) if both_maps else value
            else:
                if not isinstance(node.get(key), (dict, list)):
                    node[key] = MarkedMap(mark=mark)
                node = node[key]
        else:
            raise ConfigError("cannot set a key inside a scalar", mark=mark, path=here)
    _mark_path(tree, keys, mark)


def _stamp(value: Any, mark: Mark) -> None:
    """Give every node of a parsed --set value the --set mark (its own lines mean nothing)."""
    if isinstance(value, MarkedMap):
        value.mark = mark
        for k, v in value.items():
            value.key_marks[k] = mark
            _stamp(v, mark)
    elif isinstance(value, MarkedList):
        value.mark = mark
        value.item_marks = [mark] * len(value)
        for v in value:
            _stamp(v, mark)


def _mark_path(tree: Any, keys: list[str], mark: Mark) -> None:
    node = tree
    for key in keys:
        if isinstance(node, MarkedMap):
            node.key_marks[key] = mark
            node = node.get(key)
        elif isinstance(node, MarkedList) and key.lstrip("-").isdigit():
            idx = int(key)
            if -len(node) <= idx < len(node):
                node.item_marks[idx] = mark
                node = node[idx]
        else:
            return
