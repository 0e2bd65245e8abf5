"""Diagnostics: one problem found in a file, reported the way a compiler reports one.

``FILE:LINE:COL: error: WHERE: MESSAGE``, with 1-based line and column of the offending key or
value (``FILE: error: MESSAGE`` for the file as a whole, a missing one say). Also the translation of pydantic's validation errors into such diagnostics, in plain words
and without ever rendering the user's input into a message (a few hundred bytes of YAML can
expand into gigabytes of text).
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from decimal import Decimal
from typing import Annotated, Any, Literal, get_args, get_origin

Severity = Literal["error", "warning", "waived"]

#: Where a dotted path such as ``responses.high.easy.relevant`` sits in a file:
#: path tuple -> (line, column) of its key, and of its value. Both 1-based.
Path = tuple[str | int, ...]


@dataclass(frozen=True)
class Positions:
    """Line and column of every key and value of a parsed YAML document."""

    keys: dict[Path, tuple[int, int]] = field(default_factory=dict)
    values: dict[Path, tuple[int, int]] = field(default_factory=dict)

    def of_key(self, path: Path) -> tuple[int, int]:
        """The key's position, else the closest enclosing one that is known."""
        return self._nearest(self.keys, path)

    def of_value(self, path: Path) -> tuple[int, int]:
        """The value's position, else the closest enclosing one that is known."""
        return self._nearest(self.values, path)

    def _nearest(self, table: dict[Path, tuple[int, int]], path: Path) -> tuple[int, int]:
        for end in range(len(path), -1, -1):
            found = table.get(path[:end]) or self.keys.get(path[:end])
            if found:
                return found
        return (1, 1)


@dataclass(frozen=True)
class Diagnostic:
    """One problem in one file. ``where`` is the dotted path of the key, or '' for the file.

    ``line`` and ``col`` are 0 for a problem of the file as a whole (missing, a folder, too
    large): it has no line, so none is shown (``nosuch: error: no such file ...``)."""

    file: str
    line: int
    col: int
    severity: Severity
    where: str
    message: str
    rule: str | None = None

    def format(self) -> str:
        """One line, always: a key such as ``"a\\nb"`` is shown escaped, never as a line break."""
        where = f"{self.where}: " if self.where else ""
        at = f":{self.line}:{self.col}" if self.line else ""
        text = f"{self.file}{at}: {self.severity}: {where}{self.message}"
        return text if text.isprintable() else "".join(
            c if c.isprintable() else repr(c)[1:-1] for c in text)

    def as_dict(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "line": self.line or None,
            "col": self.col or None,
            "severity": self.severity,
            "where": self.where,
            "message": self.message,
            "rule": self.rule,
        }


def dotted(path: Path) -> str:
    """``('responses', 'high', 'easy')`` -> ``responses.high.easy``; list items as ``[2]``."""
    out = ""
    for part in path:
        part = part if isinstance(part, int) else clip(str(part))
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def clip(text: str, limit: int = 40) -> str:
    """A key the user wrote, cut to ``limit`` characters for a message (keys can be huge)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def did_you_mean(word: str, known: list[str]) -> str:
    """`` (did you mean 'high'?)`` where a known name is close to ``word``, else ''."""
    close = difflib.get_close_matches(word.lower(), known, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def short(value: Any, limit: int = 24) -> str:
    """A short, safe rendering of a scalar the user wrote, for a message; never a container."""
    if isinstance(value, (dict, list, tuple)):
        return "a mapping" if isinstance(value, dict) else "a list"
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "true" if value else "false"
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def lookup(data: Any, path: Path) -> Any:
    """The value at ``path`` in nested dicts and lists, or ``None`` where there is none."""
    for part in path:
        if isinstance(data, dict) and part in data:
            data = data[part]
        elif isinstance(data, (list, tuple)) and isinstance(part, int) and 0 <= part < len(data):
            data = data[part]
        else:
            return None
    return data


def _model_fields(model: type, path: Path) -> list[str]:
    """The keys a pydantic model allows at ``path`` (for did-you-mean), or [] if unknown."""
    from pydantic import BaseModel

    current: Any = model
    for part in path:
        if not (isinstance(current, type) and issubclass(current, BaseModel)):
            return []
        info = _keyed(current).get(str(part))
        if info is None:
            return []
        current = _inner_model(info.annotation)
    if isinstance(current, type) and issubclass(current, BaseModel):
        return list(_keyed(current))
    return []


def _keyed(model: Any) -> dict[str, Any]:
    """A model's fields by the key a file writes: the alias where a field has one."""
    return {info.alias or name: info for name, info in model.model_fields.items()}


def _inner_model(annotation: Any) -> Any:
    """The BaseModel inside ``X | None`` or ``Annotated[X, ...]``, else the annotation."""
    from typing import get_args

    from pydantic import BaseModel

    for arg in (annotation, *get_args(annotation)):
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return annotation


def from_validation_error(
    exc: Any, *, file: str, data: Any, positions: Positions, model: type, settings: bool = False
) -> list[Diagnostic]:
    """Translate a pydantic ``ValidationError`` into diagnostics with file positions.

    ``data`` is what was validated (to read offending scalars back, safely); ``model`` is the
    root model (to list the keys allowed where an unknown key was found). ``settings`` is true
    for a run's settings: a value out of range is told the setting's whole range, never that
    it looks like a percentage (that hint is for a profile's probabilities, often copied from
    a table of percentages; ``--epsilon 2`` is not 2%).
    """
    out: list[Diagnostic] = []
    seen: set[tuple[Path, str]] = set()
    for err in exc.errors(include_input=False, include_url=False, include_context=True):
        is_key = err["loc"][-1:] == ("[key]",)
        loc: Path = tuple(p for p in err["loc"] if not (isinstance(p, str) and "[" in p))
        loc = _strip_union_branches(loc)
        if is_key:
            err = {**err, "type": "extra_key"}
        if err["type"] == "too_short" and lookup(data, loc):
            continue  # the list was given; its items' own errors say what is wrong
        message = _message(err, loc, data, model, settings)
        key = (loc, message)
        if key in seen:
            continue
        seen.add(key)
        if err["type"] in ("extra_forbidden", "missing", "extra_key"):
            line, col = positions.of_key(loc)
        else:
            line, col = positions.of_value(loc)
        where = loc[:-1] if err["type"] == "missing" else loc
        out.append(Diagnostic(file, line, col, "error", dotted(where), message))
    out.sort(key=lambda d: (d.line, d.col))
    return out


def _strip_union_branches(loc: Path) -> Path:
    """pydantic adds the union branch to a location (``..., 'float', ...``); drop it."""
    branches = {"float", "int", "str", "bool", "function-after", "constrained-float", "tagged-union"}
    return tuple(p for p in loc if not (isinstance(p, str) and p in branches))


def _message(err: dict[str, Any], loc: Path, data: Any, model: type, settings: bool) -> str:
    kind = err["type"]
    ctx = err.get("ctx") or {}
    value = lookup(data, loc)
    name = clip(str(loc[-1])) if loc else ""
    if kind == "extra_forbidden":
        allowed = _model_fields(model, loc[:-1])
        hint = did_you_mean(name, allowed)
        listing = f"; allowed here: {', '.join(allowed)}" if allowed and not hint else ""
        return f"unknown key '{name}'{hint}{listing}"
    if kind == "extra_key":
        expected = [o.strip().strip("'") for o in
                    str(ctx.get("expected", "")).replace(" or ", ", ").split(",") if o.strip()]
        return f"unknown name '{name}'{did_you_mean(name, expected)}; use one of {', '.join(expected)}"
    if kind == "missing":
        return f"missing required key '{name}'"
    if kind in ("float_type", "int_type", "float_parsing", "int_parsing"):
        what = "a whole number" if kind.startswith("int") else "a number"
        hint = _number_hint(value) if what == "a number" else ""
        return f"expected {what}, found {_kind_of(value)}{hint}"
    if kind == "finite_number":
        return "must be a finite number, not NaN or infinity"
    if kind in ("greater_than_equal", "greater_than", "less_than_equal", "less_than") and settings:
        allowed = _allowed_range(model, loc)
        if allowed:
            return f"{_plain_number(value)} is out of range: it must be {allowed}"
    if kind in ("greater_than_equal", "greater_than", "less_than_equal", "less_than"):
        bound = ctx.get("ge", ctx.get("gt", ctx.get("le", ctx.get("lt"))))
        words = {
            "greater_than_equal": "at least",
            "greater_than": "more than",
            "less_than_equal": "at most",
            "less_than": "less than",
        }[kind]
        shown = f"{bound:,}" if isinstance(bound, int) else f"{bound:g}"
        text = f"{short(value)} is out of range: it must be {words} {shown}"
        if (
            not settings
            and kind == "less_than_equal"
            and bound == 1
            and isinstance(value, (int, float))
            and 2 <= value <= 100
        ):
            text += f"; it looks like a percentage: write {value / 100:g} for {value:g}%"
        return text
    if kind in ("literal_error", "enum"):
        expected = ctx.get("expected", "")
        options = [o.strip().strip("'") for o in str(expected).replace(" or ", ", ").split(",")]
        options = [o for o in options if o]
        hint = did_you_mean(str(value), options) if isinstance(value, str) else ""
        return f"{short(value)} is not allowed here{hint}; use one of {', '.join(options)}"
    if kind in ("string_type",):
        quote = "; put it in quotes to make it text" if isinstance(value, (int, float)) else ""
        return f"expected text, found {_kind_of(value)}{quote}"
    if kind == "string_too_short":
        return f"is too short: write at least {ctx.get('min_length')} characters"
    if kind == "string_pattern_mismatch":
        return "use only letters, digits, '-', '_' and '.', starting with a letter or digit"
    if kind in ("dict_type", "model_type", "model_attributes_type"):
        return f"expected a mapping of keys, found {_kind_of(value)}"
    if kind in ("tuple_type", "list_type"):
        return f"expected a list, found {_kind_of(value)}"
    if kind == "too_short":
        return "must not be empty"
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    return str(err["msg"])


def _kind_of(value: Any) -> str:
    if isinstance(value, bool):
        return f"the boolean {short(value)}"
    if isinstance(value, str):
        return f"the text {short(value)}"
    if value is None:
        return "nothing (null)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return short(value)


_DECIMAL_COMMA = re.compile(r"\s*([-+]?[0-9]+),([0-9]+)\s*")
_PERCENT = re.compile(r"\s*([-+]?[0-9]+(?:[.,][0-9]+)?)\s*%\s*")


def _number_hint(value: Any) -> str:
    """What to write instead of text that is a number written the way a person writes one:
    ``0,7`` (a decimal comma) or ``85%`` (a percentage); '' for any other value."""
    if not isinstance(value, str) or len(value) > 24:
        return ""
    comma = _DECIMAL_COMMA.fullmatch(value)
    if comma:
        return f"; write {comma[1]}.{comma[2]} with a decimal point"
    percent = _PERCENT.fullmatch(value)
    if percent:
        fraction = Decimal(percent[1].replace(",", ".")).scaleb(-2).normalize()
        return f"; it looks like a percentage: write {fraction:f} for {value.strip()}"
    return ""


def _plain_number(value: Any) -> str:
    """``2`` for the 2.0 a command-line option parses ``--epsilon 2`` into; else ``short``."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return short(value)


def _allowed_range(model: type, loc: Path) -> str:
    """The range the field at ``loc`` allows, in words (``from 0 to 1``, ``more than 0 and at
    most 1``), read from its declared bounds; '' where none are known."""
    from pydantic import BaseModel

    current: Any = model
    info = None
    depth = 0
    for depth, part in enumerate(loc, 1):  # noqa: B007 - read after the loop
        if not (isinstance(current, type) and issubclass(current, BaseModel)):
            return ""
        info = _keyed(current).get(str(part))
        if info is None:
            return ""
        current = _inner_model(info.annotation)
        if not (isinstance(current, type) and issubclass(current, BaseModel)):
            break
    if info is None:
        return ""
    metadata = list(info.metadata)
    if depth < len(loc):  # an item of a tuple, or a value of a mapping: its own bounds
        metadata = []
        for arg in get_args(info.annotation):
            for part in get_args(arg)[1:] if get_origin(arg) is Annotated else ():
                metadata += getattr(part, "metadata", [part])
    bounds = {}
    for item in metadata:
        for name in ("ge", "gt", "le", "lt"):
            if getattr(item, name, None) is not None:
                bounds[name] = getattr(item, name)
    shown = {k: f"{v:,}" if isinstance(v, int) else f"{v:g}" for k, v in bounds.items()}
    low = ("ge", "at least") if "ge" in shown else ("gt", "more than") if "gt" in shown else None
    high = ("le", "at most") if "le" in shown else ("lt", "less than") if "lt" in shown else None
    if low and high and low[0] == "ge" and high[0] == "le":
        return f"from {shown['ge']} to {shown['le']}"
    return " and ".join(f"{words} {shown[name]}" for name, words in filter(None, (low, high)))
