"""Editing a profile's YAML text the way a person would: only the values changed, comments and
layout kept; and saving it only over the version that was opened.

An edit is ``(path, value)``: ``path`` a tuple of keys (``("responses", "high", "easy",
"relevant")``), ``value`` what was typed in the form (``"0.8"``, ``"Mrs K"``) or ``None`` to
remove the key. A value whose key the file already holds as a one-line scalar is rewritten in
place, character for character, so the aligned flow rows of a profile (``easy:      {relevant:
0.9, ...}``) keep their alignment. A key added to, or removed from, a block mapping is a whole
line inserted or deleted (``clinical:`` and ``  mmse: 22`` appended after the last key). The
rest (a key added inside a ``{...}`` row, a multi-line value replaced) goes through
ruamel.yaml's round-trip mode, which keeps comments and key order but not the spaces that align
columns. No library splices a value in place, hence the lines here that do.

What is written is exactly the text the page checked (``apply_edits`` is pure), so the saved
file validates as the page said.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pwdsim.errors import PwdsimError

#: A number as YAML 1.2's core schema reads one: written to the file as typed.
_NUMBER = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")
#: Text that stays a plain (unquoted) scalar in block context; anything else is double-quoted.
_PLAIN = re.compile(r"[A-Za-z][A-Za-z0-9 _.,()'/&+-]*")
#: Words YAML reads as something other than text when unquoted.
_SPECIAL = {"true", "false", "null", "yes", "no", "on", "off", "y", "n", "~"}


class EditError(PwdsimError):
    """The text cannot be edited as a form: it is not a YAML mapping, or a key the form edits
    holds a list or a mapping where a value belongs."""


class ConflictError(PwdsimError):
    """The file changed on disk since it was opened; saving would lose those changes."""


@dataclass(frozen=True)
class FileState:
    """What a file was when it was opened: the sha256 of its bytes and its mtime (ns)."""

    sha256: str
    mtime_ns: int


def file_state(path: Path) -> FileState:
    """The ``FileState`` of ``path`` now: ``ConflictError`` when it is no longer a regular file
    of at most ``MAX_BYTES`` (it cannot be what was opened)."""
    from pwdsim.profiles.inputs import NotRegular, TooLarge, open_regular
    from pwdsim.profiles.yamlio import MAX_BYTES

    try:
        with open_regular(path, MAX_BYTES) as handle:
            return file_state_of(handle)[1]
    except (NotRegular, TooLarge):
        raise ConflictError(f"{path.name} is no longer the profile file that was opened (it "
                            "is now another kind of file, or too large); reload it") from None


def file_state_of(handle: Any) -> tuple[bytes, FileState]:
    """The bytes of the open file ``handle`` and their ``FileState`` (the mtime of the same
    descriptor, so that both describe one file even if the name is renamed meanwhile)."""
    import os

    raw = handle.read()
    return raw, FileState(hashlib.sha256(raw).hexdigest(), os.fstat(handle.fileno()).st_mtime_ns)


def scalar_text(value: str, kind: str, *, flow: bool) -> str:
    """The YAML for ``value`` typed in a form field of ``kind`` (``"number"`` or ``"text"``).

    A number that reads as one is written as typed (``1e-3`` stays ``1e-3``); anything else,
    double-quoted (JSON's escapes are YAML's), so that the checker reads exactly what was typed
    and says what is wrong with it (``"0,8"``: a decimal comma). Text stays plain where YAML
    would read it back unchanged (no commas inside a ``{...}`` row), else it is quoted.
    """
    value = value.strip() if kind == "number" else value
    if kind == "number" and _NUMBER.fullmatch(value):
        return value
    if (kind == "text" and _PLAIN.fullmatch(value) and value == value.rstrip()
            and value.lower() not in _SPECIAL and not (flow and "," in value)):
        return value
    return _double_quoted(value)


def _double_quoted(value: str) -> str:
    """``value`` as a YAML double-quoted scalar: JSON's escapes (YAML's too), and every
    character YAML does not allow as written (controls, DEL, line separators) escaped."""
    quoted = json.dumps(value, ensure_ascii=False)
    return "".join(c if c.isprintable() else
                   (f"\\u{ord(c):04x}" if ord(c) <= 0xFFFF else f"\\U{ord(c):08x}")
                   for c in quoted)


def apply_edits(text: str, edits: Iterable[tuple[Sequence[str], str | None]],
                kinds: dict[tuple[str, ...], str]) -> str:
    """``text`` with each edit applied; ``kinds[path]`` is ``"number"`` or ``"text"``.

    Raises ``EditError`` when ``text`` is not a YAML mapping or an edited key's parent is not
    a mapping. An edit that leaves a value as written changes nothing.
    """
    edits = [(tuple(path), value) for path, value in edits]
    root = _compose(text)
    splices: list[tuple[int, int, str]] = []
    structural: list[tuple[tuple[str, ...], str | None]] = []
    for path, value in edits:
        node, flow = _find(root, path)
        if value is None:
            if node is not None:
                structural.append((path, None))
            continue
        new = scalar_text(value, kinds[path], flow=flow)
        if node is not None and _is_inline_scalar(node):
            start, end = node.start_mark.index, node.end_mark.index
            if text[start:end] != new:
                splices.append((start, end, new))
        else:
            structural.append((path, new))
    for start, end, new in sorted(splices, reverse=True):
        text = _keep_comment(text[:start] + new + text[end:], start + len(new),
                             len(new) - (end - start))
    for i, (path, new) in enumerate(structural):
        lines = _in_flow(text, path, new)
        if lines is None:
            lines = _by_lines(text, path, new)
        if lines is None:  # a multi-line {...}, a key sharing its line: ruamel for the rest
            return _restructure(text, structural[i:])
        text = lines
    return text


#: The order keys are written in inside a ``{...}`` row: levels, then outcomes.
_ROW_ORDER = ("high", "medium", "low", "relevant", "irrelevant", "none")


def _in_flow(text: str, path: tuple[str, ...], new: str | None) -> str | None:
    """``text`` with the key at ``path`` added to (``key: new``) or removed from its parent
    ``{...}`` row written on one line, by splicing only inside the braces: the row's key, its
    brace's column and every other line stay as written, and a comment after the row keeps
    its column where the spaces before it allow. An added key goes where ``_ROW_ORDER`` puts
    it (after the keys before it), else last. ``None`` when the parent is not such a row."""
    import yaml

    root = _compose(text)
    parent, _ = _find(root, path[:-1])
    if (not isinstance(parent, yaml.MappingNode) or not parent.flow_style
            or parent.start_mark.line != parent.end_mark.line):
        return None
    key = path[-1]
    pairs = [(k, v) for k, v in parent.value if isinstance(k, yaml.ScalarNode)]
    if len(pairs) != len(parent.value):
        return None
    at = next((n for n, (k, _) in enumerate(pairs) if k.value == key), None)
    if new is None:
        if at is None:
            return text
        if len(pairs) == 1:
            start, end = parent.start_mark.index + 1, parent.end_mark.index - 1
        elif at == 0:
            start, end = pairs[0][0].start_mark.index, pairs[1][0].start_mark.index
        else:
            start, end = pairs[at - 1][1].end_mark.index, pairs[at][1].end_mark.index
        return _keep_comment(text[:start] + text[end:], parent.end_mark.index - (end - start),
                             -(end - start))
    if at is not None:
        return None  # an existing key: spliced in place by apply_edits
    rank = _ROW_ORDER.index(key) if key in _ROW_ORDER else len(_ROW_ORDER)
    later = next((k for k, _ in pairs if k.value in _ROW_ORDER
                  and _ROW_ORDER.index(k.value) > rank), None)
    if not pairs:
        where, piece = parent.start_mark.index + 1, f"{key}: {new}"
    elif later is not None:
        where, piece = later.start_mark.index, f"{key}: {new}, "
    else:
        where, piece = pairs[-1][1].end_mark.index, f", {key}: {new}"
    return _keep_comment(text[:where] + piece + text[where:],
                         parent.end_mark.index + len(piece), len(piece))


def _keep_comment(text: str, end: int, grown: int) -> str:
    """``text`` grown by ``grown`` characters (fewer when negative) just before ``end``: when
    the rest of that line is more values and then spaces and a comment (no quotes on the way),
    the spaces shrink (to one at least) or grow by as much, so the comment keeps its column,
    as the columns of a profile's aligned comments are written."""
    if grown == 0:
        return text
    match = _COMMENT.match(text, end)
    if not match:
        return text
    spaces = max(1, len(match.group(2)) - grown)
    return text[:match.end(1)] + " " * spaces + text[match.end(2):]


#: The rest of a line up to a comment: values without quotes or comments, spaces, ``#``.
_COMMENT = re.compile(r"([^#\"'\n]*?)( +)(?=#)")


def _by_lines(text: str, path: tuple[str, ...], new: str | None) -> str | None:
    """``text`` with the key at ``path`` added as ``key: new`` (with the mappings missing on
    the way) or removed (``new`` None; a mapping it leaves empty goes too), by inserting or
    deleting whole lines of a block mapping, so that nothing else moves. ``None`` where that
    cannot be done (a ``{...}`` mapping, an empty value on the way, a key not first on its
    line)."""
    import yaml

    root = _compose(text)
    parent, depth = root, 0
    while depth < len(path) - 1:
        child = _child(parent, path[depth])
        if child is None:
            break
        if not isinstance(child, yaml.MappingNode):
            return None
        parent, depth = child, depth + 1
    if parent.flow_style or not parent.value:
        return None
    if new is None:
        if depth < len(path) - 1 or _child(parent, path[-1]) is None:
            return text  # nothing to remove
        if len(parent.value) == 1 and len(path) > 1:
            return _by_lines(text, path[:-1], None)
        key, value = next((k, v) for k, v in parent.value if k.value == path[-1])
        start = key.start_mark.index - key.start_mark.column
        if text[start:key.start_mark.index].strip():
            return None
        return text[:start] + text[_line_end(text, _end_of(value)):]
    if depth == len(path) - 1 and _child(parent, path[-1]) is not None:
        return None  # a multi-line value replaced: ruamel
    indent = parent.value[0][0].start_mark.column
    missing = path[depth:]
    block = "".join(" " * (indent + 2 * k) + f"{key}:" + (f" {new}" if k == len(missing) - 1
                                                         else "") + "\n"
                    for k, key in enumerate(missing))
    at = _line_end(text, _end_of(parent.value[-1][1]))
    if at == len(text) and text and not text.endswith("\n"):
        block = "\n" + block
    return text[:at] + block + text[at:]


def _child(node: Any, key: str) -> Any:
    return next((v for k, v in node.value if getattr(k, "value", None) == key), None)


def _end_of(node: Any) -> Any:
    """Where ``node``'s own text ends: a block collection's last value's end (its end mark
    is the next token's start, past comments that belong to what follows)."""
    import yaml

    while (isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) and not node.flow_style
           and node.value):
        last = node.value[-1]
        node = last[1] if isinstance(node, yaml.MappingNode) else last
    return node.end_mark


def _line_end(text: str, mark: Any) -> int:
    """The start of the line after ``mark`` (``mark`` itself when it starts a line)."""
    if mark.column == 0:
        return mark.index
    newline = text.find("\n", mark.index)
    return len(text) if newline < 0 else newline + 1


def _compose(text: str) -> Any:
    import yaml

    from pwdsim.profiles.yamlio import BoundedSafeLoader

    try:
        root = yaml.compose(text, Loader=BoundedSafeLoader)
    except (yaml.YAMLError, RecursionError):
        raise EditError("the file is not valid YAML; fix it in an editor (the messages say "
                        "where), then reload it here") from None
    if not isinstance(root, yaml.MappingNode):
        raise EditError("the file is not a mapping of keys (name:, cognition:, responses:); "
                        "fix it in an editor, then reload it here")
    return root


def _find(root: Any, path: tuple[str, ...]) -> tuple[Any, bool]:
    """The node at ``path`` (``None`` where a key is missing) and whether its mapping is a
    ``{...}`` flow mapping."""
    import yaml

    node, flow = root, False
    for key in path:
        if node is None:
            return None, False
        if not isinstance(node, yaml.MappingNode):
            raise EditError(f"'{'.'.join(path)}' cannot be edited here: a part of it is not a "
                            "mapping of keys; fix it in an editor")
        flow = bool(node.flow_style)
        node = next((v for k, v in node.value if isinstance(k, yaml.ScalarNode)
                     and k.value == key), None)
    return node, flow


def _is_inline_scalar(node: Any) -> bool:
    """A plain or quoted scalar on one line: safe to replace by its characters' span."""
    import yaml

    return (isinstance(node, yaml.ScalarNode) and node.style in (None, "'", '"')
            and node.start_mark.line == node.end_mark.line)


def _restructure(text: str, edits: list[tuple[tuple[str, ...], str | None]]) -> str:
    """Keys added or removed through ruamel.yaml's round trip (comments and order kept)."""
    from ruamel.yaml import YAML
    from ruamel.yaml.comments import CommentedMap
    from ruamel.yaml.error import YAMLError

    yaml = YAML()  # round-trip mode
    yaml.width = 4096  # never fold a long line the user wrote on one
    yaml.preserve_quotes = True
    try:
        document = yaml.load(text)
    except (YAMLError, RecursionError):  # a duplicate key, which the checker reports too
        raise EditError("a key cannot be added or removed while the file has the YAML "
                        "problems shown; fix them first (in an editor if need be)") from None
    for path, new in edits:
        parent = document
        for key in path[:-1]:
            if parent.get(key) is None:
                parent[key] = CommentedMap()
            parent = parent[key]
            if not isinstance(parent, dict):
                raise EditError(f"'{'.'.join(path)}' cannot be edited here: a part of it is not "
                                "a mapping of keys; fix it in an editor")
        if new is None:
            parent.pop(path[-1], None)
        else:
            parent[path[-1]] = yaml.load(f"v: {new}\n")["v"]
    out = io.StringIO()
    yaml.dump(document, out)
    return out.getvalue()


def save_text(path: Path, text: str, opened: FileState, *, base: str) -> FileState:
    """Write ``text`` (``base``, the file's text as opened, edited) to ``path`` atomically,
    unless the file changed since it was ``opened`` (its sha256 or mtime differ, or its text is
    not ``base``): then ``ConflictError``, and the file is left as it is. -> its new state.

    The check and the rename are one step under the file's lock
    (``pwdsim.results.atomic.locked``: this process's threads and other pwdsim processes), so
    that of many saves from the same opened state exactly one succeeds. A program that takes
    no lock (an editor) saving in the instant between the check and the rename is caught
    afterwards: the file is read back, and a save whose bytes are not the file's is a
    ``ConflictError`` too (the other program's text is then on disk, and kept)."""
    from pwdsim.results.atomic import locked, write_atomic

    data = text.encode("utf-8")
    with locked(path):
        try:
            now = file_state(path)
            current = path.read_bytes().decode("utf-8-sig", "replace") if now == opened else ""
        except FileNotFoundError:
            raise ConflictError(f"{path.name} was removed or renamed since it was opened; "
                                "reload the list, or make a new profile") from None
        if now != opened or current != base:
            raise ConflictError(f"{path.name} changed on disk since it was opened (another "
                                "program saved it); reload it to see those changes, then edit "
                                "again")
        write_atomic(path, data, overwrite=True)
        try:
            saved = file_state(path)
        except FileNotFoundError:
            saved = None
    if saved is None or saved.sha256 != hashlib.sha256(data).hexdigest():
        raise ConflictError(f"{path.name} was changed by another program as it was saved; "
                            "reload it to see what is on disk, then edit again")
    return saved
