"""Editing a profile's YAML text the way a person would: only the values changed, comments and
layout kept; and saving it only over the version that was opened.

An edit is ``(path, value)``: ``path`` a tuple of keys (``("responses", "high", "easy",
"relevant")``), ``value`` what was typed in the form (``"0.8"``, ``"Mrs K"``) or ``None`` to
remove the key. A value whose key the file already holds as a one-line scalar is rewritten in
place, character for character, so the aligned flow rows of a profile (``easy:      {relevant:
0.9, ...}``) keep their alignment. Adding or removing a key goes through ruamel.yaml's
round-trip mode, which keeps comments and key order but not column alignment; no library splices
a scalar in place, hence the few lines here that do.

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
    """The ``FileState`` of ``path`` now."""
    raw = path.read_bytes()
    return FileState(hashlib.sha256(raw).hexdigest(), path.stat().st_mtime_ns)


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
        text = text[:start] + new + text[end:]
    return _restructure(text, structural) if structural else text


def _compose(text: str) -> Any:
    import yaml

    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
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

    Another program saving in the instant between the check and the rename is not detected;
    no portable lock exists for that, and editors do not take one."""
    from pwdsim.results.atomic import write_atomic

    try:
        now = file_state(path)
        current = path.read_bytes().decode("utf-8-sig", "replace")
    except FileNotFoundError:
        raise ConflictError(f"{path.name} was removed or renamed since it was opened; "
                            "reload the list, or make a new profile") from None
    if now != opened or current != base:
        raise ConflictError(f"{path.name} changed on disk since it was opened (another program "
                            "saved it); reload it to see those changes, then edit again")
    write_atomic(path, text.encode("utf-8"), overwrite=True)
    return file_state(path)
