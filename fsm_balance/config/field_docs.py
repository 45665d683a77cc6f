"""Field descriptions from the source: the trailing ``# ...`` comment of each dataclass field.

The configs document their fields where they are declared (``timestep: float = ... # [s] control
period``); the JSON Schema (:mod:`fsm_balance.config.json_schema`) carries those comments, units
included, so an editor shows exactly what the code says. Read once per class with
:mod:`tokenize` (a ``#`` inside a string is not a comment).
"""

from __future__ import annotations

import dataclasses
import inspect
import io
import re
import tokenize
from functools import cache

_FIELD = re.compile(r"^\s*([A-Za-z_]\w*)\s*:")


@cache
def field_comments(cls: type) -> dict[str, str]:
    """``{field name: comment}`` for the fields declared in ``cls``'s own body (bases included)."""
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is object or not dataclasses.is_dataclass(klass):
            continue
        out.update(_own_comments(klass))
    names = {f.name for f in dataclasses.fields(cls)}
    return {k: v for k, v in out.items() if k in names}


def class_doc(cls: type) -> str:
    """The first paragraph of the class docstring ('' for a dataclass's generated one)."""
    doc = cls.__doc__ or ""
    if not doc or doc.startswith(f"{cls.__name__}("):
        return ""
    return inspect.cleandoc(doc).split("\n\n")[0].replace("\n", " ")


def _own_comments(cls: type) -> dict[str, str]:
    try:
        source = inspect.getsource(cls)
    except (OSError, TypeError):
        return {}
    lines = source.splitlines()
    comments: dict[int, str] = {}
    try:
        for tok in tokenize.generate_tokens(io.StringIO(source).readline):
            if tok.type == tokenize.COMMENT:
                comments[tok.start[0]] = tok.string.lstrip("#").strip()
    except (tokenize.TokenError, IndentationError):
        return {}
    out: dict[str, str] = {}
    for i, line in enumerate(lines, start=1):
        m = _FIELD.match(line)
        if m and i in comments and not line.lstrip().startswith("#"):
            out[m.group(1)] = comments[i]
    return out
