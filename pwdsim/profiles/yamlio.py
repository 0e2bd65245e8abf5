"""Reading hand-written YAML strictly, with the line and column of every key and value.

PyYAML's ``safe_load`` is not strict enough for files that clinicians write by hand: it keeps
the last of two duplicate keys silently, reads ``yes``/``no``/``on``/``off`` as booleans,
reads ``1e-3`` as text, and expands aliases (a few hundred bytes can become gigabytes). This
module composes the YAML node tree itself and builds plain Python values from it under
YAML 1.2 core-schema rules, refusing what a profile never needs: anchors, aliases, tags other
than the core ones, very deep nesting, huge files, and anything that is not UTF-8 text.
Every problem is a ``Diagnostic``; nothing here raises anything but ``ProfileError``.
"""

from __future__ import annotations

import math
import re
import stat
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.events import AliasEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import BaseResolver
from yaml.scanner import Scanner

from pwdsim.errors import ProfileError
from pwdsim.profiles.diagnostics import Diagnostic, Positions, clip, dotted
from pwdsim.profiles.diagnostics import Path as KeyPath
from pwdsim.profiles.inputs import parse_number, parse_whole

#: Profiles are a few kilobytes; anything this large is refused before it is parsed.
MAX_BYTES = 1 << 20
#: Profiles nest four levels deep; this leaves room for any honest file.
MAX_DEPTH = 32
#: The most nodes (keys, values, list items) a profile or experiment file may hold: the
#: largest shipped one holds under 200. The byte limit alone does not bound the work: 1 MB
#: can write a list of 500,000 items, which PyYAML (pure Python) takes half a minute and
#: half a gigabyte to build; counted as it is read, such a file is refused after this many,
#: in a fraction of a second. A sweep file, whose cells may be listed one by one, is allowed
#: ``MAX_SWEEP_NODES``.
MAX_NODES = 1_000
MAX_SWEEP_NODES = 20_000

#: What an empty file is told it lacks (the experiment-file reader passes its own).
EMPTY_PROFILE = (
    "a profile needs at least name, cognition and responses "
    "(`pwdsim new NAME` writes one to start from)"
)

NO_SUCH_FILE = "no such file; check the path"

#: What a spreadsheet export given as a profile is told (the experiment reader passes None).
SPREADSHEET = (
    "a profile is a YAML file of 'key: value' lines: turn a response table into one with "
    "`pwdsim import TABLE --name NAME --cognition LEVEL --out NAME.yaml` (docs/data.md), or "
    "start one with `pwdsim new NAME --from moderate` and copy the numbers in"
)

_CORE = "tag:yaml.org,2002:"
_ALLOWED_TAGS = {_CORE + t for t in ("str", "int", "float", "bool", "null", "map", "seq")}


class _CoreResolver(BaseResolver):
    """YAML 1.2 core schema: only true/false are booleans, and 1e-3 is a number."""


_CoreResolver.add_implicit_resolver(
    _CORE + "bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
_CoreResolver.add_implicit_resolver(
    _CORE + "null", re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""]
)
_CoreResolver.add_implicit_resolver(
    _CORE + "int", re.compile(r"^[-+]?[0-9]+$|^0o[0-7]+$|^0x[0-9a-fA-F]+$"), list("-+0123456789")
)
_CoreResolver.add_implicit_resolver(
    _CORE + "float",
    re.compile(
        r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$"
        r"|^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$"
    ),
    list("-+.0123456789"),
)


class _Loader(Reader, Scanner, Parser, Composer, _CoreResolver):
    """Composes nodes only; refuses aliases and anchors at the event where they appear."""

    def __init__(self, text: str, max_nodes: int = MAX_NODES) -> None:
        Reader.__init__(self, text)
        Scanner.__init__(self)
        Parser.__init__(self)
        Composer.__init__(self)
        _CoreResolver.__init__(self)
        self._depth = 0
        self._nodes = 0
        self._max_nodes = max_nodes

    def compose_node(self, parent: Node | None, index: Any) -> Node:  # noqa: D102
        event = self.peek_event()
        if isinstance(event, AliasEvent) or getattr(event, "anchor", None) is not None:
            raise _Refused(
                event.start_mark,
                "YAML anchors (&name) and aliases (*name) are not supported in pwdsim files; "
                "write each value out in full",
            )
        self._depth += 1
        self._nodes += 1
        if self._depth > MAX_DEPTH:
            raise _Refused(event.start_mark, f"nested more than {MAX_DEPTH} levels deep; "
                           "check for an unclosed [ or {")
        if self._nodes > self._max_nodes:
            raise _Refused(event.start_mark, too_many_nodes(self._max_nodes))
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def too_many_nodes(limit: int) -> str:
    return (f"holds more than {limit:,} keys, values and list items (a profile holds about "
            "100); pwdsim stops reading here: is this the file you meant?")


class StructureError(yaml.YAMLError):
    """A YAML text nested deeper than ``MAX_DEPTH`` or holding more than ``MAX_NODES``
    nodes, found by ``BoundedSafeLoader`` as it composes."""


class BoundedSafeLoader(yaml.SafeLoader):
    """PyYAML's ``SafeLoader`` that stops (``StructureError``) past ``MAX_DEPTH`` levels or
    ``MAX_NODES`` nodes: for the faces that compose a profile's text themselves (the
    ``pwdsim serve`` page's form), so that they are bounded as ``parse_yaml`` is."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: D102
        self._depth += 1
        self._nodes += 1
        if self._depth > MAX_DEPTH or self._nodes > MAX_NODES:
            raise StructureError(too_many_nodes(MAX_NODES))
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


class _Refused(Exception):
    def __init__(self, mark: Any, message: str) -> None:
        self.mark = mark
        self.message = message


def read_yaml(
    path: Path | str, *, display: str | None = None, empty: str = EMPTY_PROFILE,
    spreadsheet: str | None = SPREADSHEET, profile: bool = True,
) -> tuple[Any, Positions]:
    """Read one YAML file: its value as plain dicts, lists and scalars, and their positions.

    Raises ``ProfileError`` with a ``Diagnostic`` for a missing or unreadable file, one over
    ``MAX_BYTES``, non-UTF-8 or binary content, a syntax error, a duplicate key, an anchor,
    alias or foreign tag, NaN-free checks aside (those belong to the schema), an empty file,
    or a spreadsheet export (see ``parse_yaml``). A missing profile (``profile``) is told the
    file it probably meant, or the built-in names (``builtin.missing_profile``); another
    missing file, ``NO_SUCH_FILE``.
    """
    path = Path(path)
    name = display or str(path)
    text = _read_text(path, name, profile)
    return parse_yaml(text, name, empty=empty, spreadsheet=spreadsheet)


def parse_yaml(
    text: str, name: str, *, empty: str = EMPTY_PROFILE, spreadsheet: str | None = SPREADSHEET,
    max_nodes: int = MAX_NODES,
) -> tuple[Any, Positions]:
    """Parse YAML text (see ``read_yaml``); ``name`` is the file name used in diagnostics.

    A spreadsheet export (rows of cells separated by ``;``, ``,`` or tabs) that is not YAML, or
    whose YAML is one long text, is told ``spreadsheet`` (``None``: the plain YAML message).
    More than ``max_nodes`` keys, values and items is refused where the next one starts.
    """
    loader = None
    try:
        loader = _Loader(text, max_nodes)
        node = loader.get_single_node()
    except _Refused as exc:
        raise _error(name, exc.mark, exc.message) from None
    except yaml.MarkedYAMLError as exc:
        if spreadsheet:
            _refuse_spreadsheet(text, name, spreadsheet)
        raise _syntax_error(name, exc, text) from None
    except yaml.YAMLError as exc:  # reader errors: control characters and the like
        line, col = _offset_to_line_col(text, getattr(exc, "position", 0) or 0)
        message = "contains a character YAML does not allow (a control character); remove it"
        raise ProfileError([Diagnostic(name, line, col, "error", "", message)]) from None
    finally:
        if loader is not None:
            loader.dispose()
    if node is None or (isinstance(node, ScalarNode) and node.tag == _CORE + "null"):
        raise ProfileError([Diagnostic(name, 1, 1, "error", "", f"the file is empty: {empty}")])
    if spreadsheet and not isinstance(node, MappingNode):
        _refuse_spreadsheet(text, name, spreadsheet)
    positions = Positions()
    diagnostics: list[Diagnostic] = []
    value = _build(node, (), positions, diagnostics, name)
    if diagnostics:
        raise ProfileError(diagnostics)
    return value, positions


def _read_text(path: Path, name: str, profile: bool = False) -> str:
    def fail(message: str) -> ProfileError:
        # About the file as a whole, which has no line to point at (``nosuch: error: ...``).
        return ProfileError([Diagnostic(name, 0, 0, "error", "", message)])

    try:
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise fail("is a folder, not a file")
        if not stat.S_ISREG(info.st_mode):
            raise fail("is not a regular file (a pipe or a device); give the path of a file")
        size = info.st_size
        if size > MAX_BYTES:
            raise fail(f"is {size:,} bytes; pwdsim reads files of at most {MAX_BYTES:,} bytes")
        with path.open("rb") as handle:
            raw = handle.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise fail(_missing_profile(path) if profile else NO_SUCH_FILE) from None
    except PermissionError:
        raise fail("cannot be read: permission denied") from None
    except OSError as exc:
        raise fail(f"cannot be read: {exc.strerror or exc}") from None
    except ValueError:
        raise fail("is not a valid path: it holds a NUL byte") from None
    return decode_text(raw, name)


def decode_text(raw: bytes, name: str) -> str:
    """The text of a file's bytes ``raw``: refused (``ProfileError``) when over ``MAX_BYTES``,
    binary (a NUL byte) or not UTF-8. Shared by files read from disk and text a face (the
    ``pwdsim serve`` page) sends, so that both are refused alike."""
    def fail(message: str) -> ProfileError:
        return ProfileError([Diagnostic(name, 0, 0, "error", "", message)])

    if len(raw) > MAX_BYTES:
        raise fail(f"is larger than {MAX_BYTES:,} bytes; pwdsim reads files of at most that size")
    if b"\x00" in raw:
        line = raw[: raw.index(b"\x00")].count(b"\n") + 1
        raise ProfileError([Diagnostic(name, line, 1, "error", "",
                                       "contains binary data (a NUL byte); a profile is a text file")])
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ProfileError([Diagnostic(name, line, col, "error", "",
                                       "is not UTF-8 text; save the file with UTF-8 encoding")]) from None
    return text


def _missing_profile(path: Path) -> str:
    from pwdsim.profiles.builtin import missing_profile

    return missing_profile(path)


def _offset_to_line_col(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def _error(name: str, mark: Any, message: str) -> ProfileError:
    line, col = (mark.line + 1, mark.column + 1) if mark is not None else (1, 1)
    return ProfileError([Diagnostic(name, line, col, "error", "", message)])


TAB_INDENT = "a tab character cannot indent YAML; indent with spaces"


def _syntax_error(name: str, exc: yaml.MarkedYAMLError, text: str) -> ProfileError:
    mark = exc.problem_mark or exc.context_mark
    problem = exc.problem or "invalid YAML"
    snippet = mark.get_snippet() if mark is not None else ""
    if "'\\t'" in problem or (snippet and "\t" in (snippet.splitlines() or [""])[0]):
        return _tab_errors(name, mark, text)
    message = f"YAML syntax error: {problem}"
    if exc.context:
        message += f" ({exc.context})"
    return _error(name, mark, message)


def _tab_errors(name: str, mark: Any, text: str) -> ProfileError:
    """The tab YAML stopped at, and every later line indented with a tab, so that one run
    lists them all (YAML stops at the first; a file indented with tabs has one on each line).
    Lines before the first parsed, so their tabs are allowed where they are (in quotes)."""
    first = _error(name, mark, TAB_INDENT).diagnostics[0]
    found = [first]
    lines = re.split(r"\r\n|[\r\n\x85\u2028\u2029]", text)
    for number, line in enumerate(lines[first.line:], first.line + 1):
        indent = line[: len(line) - len(line.lstrip(" \t"))]
        if "\t" in indent:
            found.append(Diagnostic(name, number, indent.index("\t") + 1, "error", "", TAB_INDENT))
    return ProfileError(found)


def _refuse_spreadsheet(text: str, name: str, message: str) -> None:
    """Raise ``ProfileError`` if ``text`` is a spreadsheet export, naming its header row."""
    found = _spreadsheet_header(text)
    if found is not None:
        line, separator = found
        cells = "tabs" if separator == "\t" else f"'{separator}'"
        raise ProfileError([Diagnostic(
            name, line, 1, "error", "",
            f"this is a spreadsheet export (a CSV file: rows of cells separated by {cells}), "
            f"not a profile; {message}",
        )])


def _spreadsheet_header(text: str) -> tuple[int, str] | None:
    """(line, separator) of the header row of a CSV export, or None. A header row has three
    cells or more and no ``key:``, and the next rows have as many separators or more; Excel's
    own ``sep=;`` line before it is skipped."""
    rows = [(n, line) for n, line in enumerate(text.splitlines(), 1) if line.strip()][:6]
    if rows and rows[0][1].strip().lower().startswith("sep="):
        rows = rows[1:]
    if not rows or ":" in rows[0][1] or rows[0][1].lstrip()[0] in "#-[{":
        return None
    number, header = rows[0]
    for separator in (";", "\t", ","):
        cells = [c.strip().strip('"') for c in header.split(separator)]
        if sum(bool(c) for c in cells) >= 3 and all(
            row.count(separator) >= len(cells) - 1 for _, row in rows[1:]
        ):
            return number, separator
    return None




def _build(node: Node, path: KeyPath, pos: Positions, out: list[Diagnostic], name: str) -> Any:
    """Plain Python value of ``node``, recording positions and problems as it goes."""
    if node.tag not in _ALLOWED_TAGS:
        out.append(_at(name, node, path, f"the tag {node.tag.replace(_CORE, '!!')} is not "
                       "allowed; pwdsim files hold only plain mappings, lists, text and numbers"))
        return None
    if isinstance(node, MappingNode):
        result: dict[Any, Any] = {}
        first_seen: dict[Any, int] = {}
        for key_node, value_node in _rejoin_decimal_commas(node):
            if not isinstance(key_node, ScalarNode):
                out.append(_at(name, key_node, path, "a key must be a plain name, not a mapping or list"))
                continue
            key = _scalar(key_node, path, out, name)
            if isinstance(key, float) and math.isnan(key):
                key = "nan"
            if not isinstance(key, str):
                key = str(key_node.value)
            child = (*path, key)
            if key in first_seen:
                out.append(_at(name, key_node, child, f"duplicate key '{clip(key)}' (first given on line "
                               f"{first_seen[key]}); keep one of them"))
                continue
            first_seen[key] = key_node.start_mark.line + 1
            pos.keys[child] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            # A block mapping or list starts on the line after its key: point at the key.
            block = isinstance(value_node, (MappingNode, SequenceNode)) and not value_node.flow_style
            mark = key_node.start_mark if block else value_node.start_mark
            pos.values[child] = (mark.line + 1, mark.column + 1)
            result[key] = _build(value_node, child, pos, out, name)
        return result
    if isinstance(node, SequenceNode):
        items = []
        for index, item in enumerate(node.value):
            child = (*path, index)
            pos.values[child] = (item.start_mark.line + 1, item.start_mark.column + 1)
            items.append(_build(item, child, pos, out, name))
        return items
    return _scalar(node, path, out, name)


def _rejoin_decimal_commas(node: MappingNode) -> list[tuple[Node, Node]]:
    """The pairs of ``node``, with a number written with a decimal comma made whole again.

    In ``{relevant: 0,7, irrelevant: 0.2}`` YAML reads ``relevant: 0`` and a key ``7`` with no
    value: a comma separates entries of a one-line mapping. An entry that is digits alone, with
    no value, right after a whole number and its comma (no space between) is the rest of that
    number: the value becomes the text ``0,7``, at the position of ``0``, so that it is
    reported as in a block mapping, where ``relevant: 0,7`` is read as that text."""
    pairs: list[tuple[Node, Node]] = []
    for key, value in node.value:
        if node.flow_style and pairs and _is_decimal_tail(pairs[-1][1], key, value):
            head = pairs[-1][1]
            joined = ScalarNode(_CORE + "str", f"{head.value},{key.value}",
                                head.start_mark, key.end_mark)
            pairs[-1] = (pairs[-1][0], joined)
            continue
        pairs.append((key, value))
    return pairs


def _is_decimal_tail(head: Node, key: Node, value: Node) -> bool:
    """Whether ``key`` (without a value) continues the number ``head`` after a bare comma."""
    return (
        isinstance(head, ScalarNode) and head.style is None
        and re.fullmatch(r"[-+]?[0-9]+", head.value) is not None
        and isinstance(key, ScalarNode) and key.style is None
        and re.fullmatch(r"[0-9]+", key.value) is not None
        and isinstance(value, ScalarNode) and value.tag == _CORE + "null" and value.value == ""
        and key.start_mark.index == head.end_mark.index + 1
    )


def _scalar(node: ScalarNode, path: KeyPath, out: list[Diagnostic], name: str) -> Any:
    tag = node.tag
    text = node.value
    if tag == _CORE + "str":
        return text
    if tag == _CORE + "null":
        return None
    if tag == _CORE + "bool":
        return text.lower() == "true"
    if tag == _CORE + "int":
        if text.lower().startswith(("0x", "0o")):
            return int(text, 0)  # the resolver's pattern admits only valid digits
        whole = parse_whole(text)
        if whole is None:
            out.append(_at(name, node, path, "is not a valid whole number"))
        return whole
    if tag == _CORE + "float":
        lowered = text.lower().lstrip("+")
        if lowered in (".inf", "-.inf", ".nan"):
            return float(lowered.replace(".", ""))
        number = parse_number(text)
        if number is None:
            out.append(_at(name, node, path, "is not a valid number"))
        return number
    return text


def _at(name: str, node: Node, path: KeyPath, message: str) -> Diagnostic:
    mark = node.start_mark
    return Diagnostic(name, mark.line + 1, mark.column + 1, "error", dotted(path), message)
