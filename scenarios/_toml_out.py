"""Write a :class:`~scenarios._model.Scenario` back to TOML (the resolved scenario).

The text is laid out for people: one ``key = value`` per line, points as inline arrays
(``outline = [[0.0, 0.0], [1.2, 0.0], ...]``), long point lists wrapped a few points per
line, and a multi-line description kept multi-line. :func:`scenarios.loads` of the text
gives a Scenario equal to the one written (tested over every built-in).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import fields
from typing import Any

import tomli_w

from . import _model as m
from ._loader import TABLES

__all__ = ["to_dict", "to_toml"]

#: Wrap an array over several lines when its one-line form is longer than this.
LINE_LENGTH = 100


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def _table(obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in fields(obj):
        if not f.compare:  # provenance fields (outline_file, source) are not content
            continue
        value = getattr(obj, f.name)
        if value is None:  # an optional key left at its default (TOML has no null)
            continue
        if f.metadata.get("omit_default") and value == f.default:  # a later key, unset
            continue
        out[f.name] = _plain(value)
    return out


def to_dict(s: m.Scenario) -> dict[str, Any]:
    """The scenario as a TOML-ready mapping with every contract key, resolved."""
    doc: dict[str, Any] = {"id": s.id, "title": s.title, "description": s.description}
    for table, (_cls, attr) in TABLES.items():
        value = getattr(s, attr)
        if table == "weld":
            if value:
                doc["weld"] = [_table(w) for w in value]
        else:
            doc[table] = _table(value)
    return doc


def _string(v: str) -> str:
    """A TOML string; multi-line text as a literal-looking multi-line basic string."""
    if "\n" in v and all(ch == "\n" or (ch >= " " and ch != "\x7f") for ch in v):
        if "\\" not in v and '"""' not in v and not v.endswith('"'):
            candidate = f'"""\n{v}"""'
            if tomllib.loads(f"v = {candidate}")["v"] == v:
                return candidate
    return tomli_w.dumps({"v": v})[len("v = ") :].rstrip("\n")


def _value(v: Any) -> str:
    """One TOML value on one line."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):  # validated scenarios never hold these
            raise ValueError(f"cannot write non-finite number {v!r}")
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _nested(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and isinstance(v[0], list)


def _fmt(v: Any, indent: str, lead: int) -> str:
    """``v`` on one line if it fits after ``lead`` characters, else wrapped."""
    one = _value(v)
    if lead + len(one) <= LINE_LENGTH or not _nested(v):
        return one
    inner = indent + "    "
    if all(_nested(x) for x in v):  # e.g. holes: one ring (wrapped if need be) per line
        rows = [inner + _fmt(x, inner, len(inner)) + "," for x in v]
    else:  # points: as many per line as fit
        rows, cur = [], inner
        for piece in (_value(x) + "," for x in v):
            if cur != inner and len(cur) + 1 + len(piece) > LINE_LENGTH:
                rows.append(cur)
                cur = inner
            cur += piece if cur == inner else " " + piece
        rows.append(cur)
    return "[\n" + "\n".join(rows) + "\n" + indent + "]"


def _assign(key: str, v: Any) -> str:
    """``key = value``, wrapping a long array of arrays over several lines."""
    return f"{key} = " + _fmt(v, "", len(key) + 3)


def _emit_table(name: str, table: dict[str, Any], *, array: bool = False) -> list[str]:
    head = f"[[{name}]]" if array else f"[{name}]"
    return ["", head, *(_assign(k, v) for k, v in table.items())]


def to_toml(s: m.Scenario) -> str:
    """Resolved TOML text; :func:`scenarios.loads` of it gives an equal Scenario.

    Examples
    --------
    >>> import scenarios
    >>> text = scenarios.to_toml(scenarios.load("paper-fea-plate-v1"))
    >>> scenarios.loads(text) == scenarios.load("paper-fea-plate-v1")
    True
    """
    doc = to_dict(s)
    lines = [f"# resolved scenario {s.id}"]
    if s.plate.outline_file:
        lines.append(f"# plate outline read from {s.plate.outline_file}")
    for key in ("id", "title", "description"):
        lines.append(_assign(key, doc[key]))
    for name, value in doc.items():
        if name in ("id", "title", "description"):
            continue
        if name == "weld":
            for w in value:
                lines += _emit_table("weld", w, array=True)
        else:
            lines += _emit_table(name, value)
    return "\n".join(lines) + "\n"
