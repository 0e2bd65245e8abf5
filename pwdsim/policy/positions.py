"""Where each value of a JSON document sits: path -> (line, column), both 1-based.

Python's ``json`` parses values but forgets where they were; a policy file's errors must name
``FILE:LINE:COL``. ``json_positions`` scans the same text once more (after ``json.loads`` has
accepted it, so the text is valid JSON) and records the position of every value, keyed by its
path (object keys and array indices), e.g. ``("rule", "NR")`` or ``("belief", "alphas", 3, 0)``.
Pure Python, no dependency: the robot runtime loads policies with it.
"""

from __future__ import annotations

import json

Path = tuple[str | int, ...]

_WS = " \t\n\r"


def json_positions(text: str) -> dict[Path, tuple[int, int]]:
    """The (line, column) of every value of the valid JSON document ``text``, by path."""
    found: dict[Path, tuple[int, int]] = {}
    # Line starts, to turn an offset into (line, column).
    starts = [0]
    for i, ch in enumerate(text):
        if ch == "\n":
            starts.append(i + 1)

    def where(offset: int) -> tuple[int, int]:
        lo, hi = 0, len(starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if starts[mid] <= offset:
                lo = mid
            else:
                hi = mid - 1
        return lo + 1, offset - starts[lo] + 1

    def skip(i: int) -> int:
        while i < len(text) and text[i] in _WS:
            i += 1
        return i

    def string_end(i: int) -> int:
        i += 1  # the opening quote
        while text[i] != '"':
            i += 2 if text[i] == "\\" else 1
        return i + 1

    def value(i: int, path: Path) -> int:
        i = skip(i)
        found[path] = where(i)
        ch = text[i]
        if ch == "{":
            i = skip(i + 1)
            if text[i] == "}":
                return i + 1
            while True:
                i = skip(i)
                end = string_end(i)
                key = json.loads(text[i:end])
                i = skip(end) + 1  # the colon
                i = skip(value(i, (*path, key)))
                if text[i] == "}":
                    return i + 1
                i += 1  # the comma
        if ch == "[":
            i = skip(i + 1)
            if text[i] == "]":
                return i + 1
            k = 0
            while True:
                i = skip(value(i, (*path, k)))
                k += 1
                if text[i] == "]":
                    return i + 1
                i += 1
        if ch == '"':
            return string_end(i)
        while i < len(text) and text[i] not in _WS + ",]}":
            i += 1
        return i

    value(0, ())
    return found
