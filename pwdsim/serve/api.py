"""What the page asks, answered by the library: pure functions from a request's JSON to a
response's JSON. No HTTP here (``pwdsim.serve.app`` routes to these).

Every profile the page shows is checked by ``pwdsim.profiles.check`` and rendered by
``pwdsim.report.profiles.validation_json``, the functions behind ``pwdsim validate --json``,
so the page and the command cannot disagree; the optimum is ``pwdsim.sim.exact.solve``'s. The page
edits a form; the text it checks is the file's text with those edits applied
(``pwdsim.serve.save.apply_edits``), and that text is what a save writes.

A request that is malformed (a missing field, a wrong type) raises ``BadRequest``, which the
app answers with status 400 and the message.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any

from pwdsim.errors import PwdsimError
from pwdsim.profiles.model import NAME_PATTERN, NAME_RULE
from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES, ENGAGEMENT_LEVELS

#: The form's fields other than the response tables: path, kind, label.
TOP_FIELDS: tuple[tuple[tuple[str, ...], str, str], ...] = (
    (("name",), "text", "Name"),
    (("cognition",), "text", "Cognition"),
    (("description",), "text", "Description"),
    (("source",), "text", "Source of the numbers"),
    (("clinical", "mmse"), "number", "MMSE (0-30)"),
    (("clinical", "moca"), "number", "MoCA (0-30)"),
    (("clinical", "cdr"), "number", "CDR (0, 0.5, 1, 2 or 3)"),
    (("clinical", "notes"), "text", "Clinical notes"),
    *((("waivers", rule), "text", f"Waiver of {rule}") for rule in (
        "difficulty-order", "engagement-order", "cognition-relevant", "cognition-irrelevant")),
)
#: The outcomes a person types per cell; ``none`` is computed (and rewritten where written).
TYPED_OUTCOMES = ("relevant", "irrelevant")
#: Profile files the page lists and opens.
SUFFIXES = (".yaml", ".yml")
_NAME = re.compile(NAME_PATTERN)


class BadRequest(PwdsimError):
    """A request the page would never send: a missing or mistyped field, a refused path."""


class NotFound(PwdsimError):
    """A profile file or a training job that does not exist."""


class Conflict(PwdsimError):
    """The file changed on disk since the page opened it, or a new file's name is taken."""


def field_kinds(levels: tuple[str, ...] = ENGAGEMENT_LEVELS) -> dict[tuple[str, ...], str]:
    """Every editable path and its kind (``number`` or ``text``)."""
    kinds = {path: kind for path, kind, _ in TOP_FIELDS}
    for level in levels:
        for difficulty in DIFFICULTIES:
            for outcome in (*TYPED_OUTCOMES, "none"):
                kinds[("responses", level, difficulty, outcome)] = "number"
    return kinds


#: The outcomes of a turn whose next engagement a session profile's ``dynamics:`` gives.
TURN_OUTCOMES = ("no_follow_up", "relevant", "irrelevant", "none")


def dynamics_kinds() -> dict[tuple[str, ...], str]:
    """Every editable path of a ``dynamics:`` section: the turns, the start levels, and each
    row's next levels (a row per outcome, or per outcome and difficulty)."""
    kinds: dict[tuple[str, ...], str] = {("dynamics", "turns"): "number",
                                         ("dynamics", "source"): "text"}
    for nxt in ENGAGEMENT_LEVELS:
        kinds[("dynamics", "start", nxt)] = "number"
        for level in ENGAGEMENT_LEVELS:
            for outcome in TURN_OUTCOMES:
                kinds[("dynamics", "engagement", level, outcome, nxt)] = "number"
                for difficulty in DIFFICULTIES:
                    kinds[("dynamics", "engagement", level, outcome, difficulty, nxt)] = "number"
    return kinds


def caregiver_kinds() -> dict[tuple[str, ...], str]:
    """Every editable path of the ``caregiver:`` and ``safety:`` sections (docs/caregiver.md)."""
    kinds = {("caregiver", "source"): "text", ("caregiver", "cost"): "number",
             ("caregiver", "comes"): "number", ("safety", "low_turns"): "number",
             ("safety", "calls"): "number"}
    for row in ("after", "otherwise"):
        for level in ENGAGEMENT_LEVELS:
            kinds[("caregiver", row, level)] = "number"
    return kinds


KINDS = {**field_kinds(), **dynamics_kinds(), **caregiver_kinds()}

#: A sensor's fields other than its rows: kind, as the form edits them.
SENSOR_FIELDS = {"source": "text", "cost": "number", "when": "text"}
_SENSOR_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9-]*")


def kind_of(path: tuple[str, ...]) -> str | None:
    """The kind (``number`` or ``text``) of an editable ``path``, or None: the fixed fields of
    ``KINDS``, and a sensor's (its name is the file's own, so its paths are matched):
    ``sensors.NAME.source|cost|when`` and ``sensors.NAME.reads.LEVEL.NEXT``."""
    if path in KINDS:
        return KINDS[path]
    if len(path) < 3 or path[0] != "sensors" or not _SENSOR_NAME.fullmatch(path[1]):
        return None
    if len(path) == 3:
        return SENSOR_FIELDS.get(path[2])
    if (len(path) == 5 and path[2] == "reads" and path[3] in ENGAGEMENT_LEVELS
            and path[4] in ENGAGEMENT_LEVELS):
        return "number"
    return None


class _Kinds(dict):
    """``KINDS`` with the sensors' paths (``kind_of``), for ``apply_edits``."""

    def __missing__(self, path: tuple[str, ...]) -> str:
        kind = kind_of(path)
        if kind is None:
            raise KeyError(path)
        return kind


# ---- paths -----------------------------------------------------------------------------------


def resolve(folder: Path, name: Any) -> Path:
    """The profile file ``name`` (relative, as the page lists it) inside ``folder``.

    Refused (``BadRequest``): anything but a plain relative path of a ``.yaml``/``.yml`` file,
    an absolute path, ``..``, or a path that resolves (through a link) outside ``folder``.
    """
    if not isinstance(name, str) or not name or "\x00" in name or "\\" in name:
        raise BadRequest("'path' must be the name of a profile file in the served folder")
    _check_name(name)
    relative = Path(name)
    if relative.is_absolute() or name.startswith("/") or ".." in relative.parts:
        raise BadRequest(f"'{name[:60]}' is outside the served folder; only the files listed "
                         "can be opened or saved")
    if relative.suffix not in SUFFIXES:
        raise BadRequest(f"'{name[:60]}' is not a profile file: give a .yaml or .yml name")
    root = folder.resolve()
    try:
        target = (root / relative).resolve()
    except (OSError, RuntimeError):  # a loop of links
        raise BadRequest(f"'{name[:60]}' cannot be resolved (a loop of links?); only the files "
                         "listed can be opened or saved") from None
    if not target.is_relative_to(root):
        raise BadRequest(f"'{name[:60]}' leads outside the served folder; only the files listed "
                         "can be opened or saved")
    return target


#: The longest file name (bytes of UTF-8) and path the page may give: most file systems'
#: NAME_MAX and a bound well under PATH_MAX. Longer names are refused before the file system
#: is asked (which would fail with "File name too long").
MAX_NAME_BYTES = 255
MAX_PATH_BYTES = 1024


def _check_name(name: str) -> None:
    """``BadRequest`` for a name no file can have: not UTF-8 (a lone surrogate, which JSON's
    ``\\ud800`` escape can send), or too long."""
    try:
        encoded = name.encode("utf-8")
    except UnicodeEncodeError:
        raise BadRequest("the file name holds a character that is not text (a lone surrogate); "
                         "give the name of a profile file as the list shows it") from None
    if len(encoded) > MAX_PATH_BYTES or any(len(part) > MAX_NAME_BYTES
                                            for part in encoded.split(b"/")):
        raise BadRequest(f"the file name is too long (at most {MAX_NAME_BYTES} bytes a name, "
                         f"{MAX_PATH_BYTES} a path); choose a shorter one")


def read_profile(path: Path, name: str) -> tuple[bytes, Any]:
    """The bytes of the profile file ``path`` and their ``FileState``, read only when it is a
    regular file of at most ``MAX_BYTES`` (a FIFO would block a server thread forever; a
    1.5 GB file would be read whole). ``NotFound``; ``pwdsim.profiles.inputs.TooLarge``
    (unread); ``BadRequest`` with the reason otherwise."""
    from pwdsim.profiles.inputs import NotRegular, TooLarge, open_regular
    from pwdsim.profiles.yamlio import MAX_BYTES
    from pwdsim.serve.save import file_state_of

    try:
        with open_regular(path, MAX_BYTES) as handle:
            return file_state_of(handle)
    except FileNotFoundError:
        raise NotFound(f"{name}: no such profile file in the served folder") from None
    except NotRegular as exc:
        raise BadRequest(f"{name[:60]}: {exc.reason}") from None
    except TooLarge:
        raise
    except OSError as exc:
        raise BadRequest(f"{name[:60]}: cannot be read: {exc.strerror or exc}") from None


def profile_files(folder: Path) -> list[str]:
    """The profile files of ``folder`` (not its subfolders), as the page names them."""
    return sorted(p.name for p in folder.iterdir() if p.suffix in SUFFIXES and p.is_file())


# ---- checking ----------------------------------------------------------------------------------


def validation(text: str, display: str, folder: Path) -> tuple[dict[str, Any], Any]:
    """``pwdsim validate FOLDER --json``'s document for the file ``display`` of ``folder``
    if it held ``text``, and the ``Report`` (its profile is ``None`` when invalid): the text
    is checked together with the folder's other profiles as they are on disk, as the list of
    the folder checks them (``listing``), so the form and the list always agree (the cohort's
    warnings included)."""
    from pwdsim.profiles.check import check_text, check_together
    from pwdsim.report.profiles import validation_json

    report = check_text(text, display, folder)
    own, inside = Path(display).name, Path(display).parent
    names = sorted({*profile_files(folder), own}) if folder.is_dir() else [own]
    reports = [report if n == own else _disk_report(folder, n, str(inside / n)) for n in names]
    check_together(reports)
    return validation_json([report]), report


#: The folder's profiles as checked on disk, by (name, size, mtime): the form checks its text
#: against them at every key, and a file is read again only when it changes.
_DISK: dict[tuple[str, str, int, int], Any] = {}


def _disk_report(folder: Path, name: str, display: str | None = None) -> Any:
    """A fresh ``Report`` (before the across-profile rules) of the file ``name`` of
    ``folder`` (shown as ``display``, its path in the served folder); ``check_together``
    appends to it, so each call gets its own list."""
    from pwdsim.profiles.check import Report, check_file

    path = folder / name
    try:
        stat = path.stat()
        key = (str(path), display or name, stat.st_size, stat.st_mtime_ns)
    except OSError:
        key = None
    report = _DISK.get(key) if key else None
    if report is None:
        report = check_file(path, display=display or name)
        if key:
            if len(_DISK) > 512:
                _DISK.clear()
            _DISK[key] = report
    return Report(report.file, report.profile, list(report.diagnostics), report.positions)


def listing(folder: Path) -> dict[str, Any]:
    """The profiles of ``folder`` with their status as ``pwdsim validate FOLDER`` gives it,
    and the built-in profiles a new one can start from."""
    from pwdsim.profiles.builtin import builtin_profiles, session_profiles
    from pwdsim.profiles.check import check_together

    names = profile_files(folder)
    reports = [_disk_report(folder, n) for n in names]
    check_together(reports)
    files = [{"path": n, "profile": r.profile.name if r.profile is not None else None,
              "status": r.status(), "errors": len(r.errors), "warnings": len(r.warnings)}
             for n, r in zip(names, reports, strict=True)]
    return {"folder": str(folder), "files": files,
            "builtins": [*builtin_profiles(), *session_profiles()]}


def solutions(profile: Any) -> list[dict[str, Any]]:
    """Per engagement level, ``pwdsim solve --json``'s level with each action's label
    (``[1.0, D]``), whether it is optimal, and V*."""
    from pwdsim.report.notation import label
    from pwdsim.report.recommend import action_words
    from pwdsim.report.runs import solution_json
    from pwdsim.sim.settings_file import load_settings
    from pwdsim.sim.exact.solve import solve

    solved = solve(profile, load_settings(None))
    document = solution_json(profile, solved)
    out = []
    for level, solution in zip(document["levels"], solved):
        for a, action in enumerate(level["actions"]):
            action["label"] = label(solution.actions[a])
            action["words"] = action_words(solution.actions[a])
            action["optimal"] = a in solution.optimal
        level["optimal_labels"] = [label(solution.actions[a]) for a in solution.optimal]
        level["optimal_words"] = [action_words(solution.actions[a]) for a in solution.optimal]
        level["v_star"] = solution.v_star
        if level["gap"] is not None and not math.isfinite(level["gap"]):
            level["gap"] = None  # every action optimal: no next best (JSON has no infinity)
        out.append(level)
    return out


#: The page's recommendation: profiles drawn and their root seed. 1,000 draws (not
#: ``recommend``'s 4,000) keep it quick as the user types (about 0.07 s for the moderate user
#: with ranges on every cell, against 0.15 s); the share's standard error is then at most
#: sqrt(0.25 / 1000) = 0.016. The seed is fixed, so ``pwdsim recommend FILE --draws 1000
#: --seed 0`` gives exactly what the page shows (the answer carries both).
RECOMMEND_DRAWS = 1000
RECOMMEND_SEED = 0


def recommendation(folder: Path, body: Any) -> dict[str, Any]:
    """``{"path", "text", "edits"}`` -> ``{"draws", "seed", "command", "recommendation",
    "refused"}``: ``recommendation`` is ``pwdsim recommend --json --draws RECOMMEND_DRAWS
    --seed RECOMMEND_SEED``'s document for the text with the edits applied, ``None`` when the
    profile has errors or when ``recommend`` refuses it (a profile with sessions), and
    ``refused`` then says why. Its own request (not a field of ``check``'s answer): a fitted
    profile's preposterior analysis takes seconds, and the checks must not wait for it."""
    from pwdsim.data.recommend import recommend
    from pwdsim.report.recommend import recommendation_json
    from pwdsim.sim.settings_file import load_settings

    name, report = _edited_report(folder, body)
    out: dict[str, Any] = {"draws": RECOMMEND_DRAWS, "seed": RECOMMEND_SEED,
                           "command": f"pwdsim recommend {name} --draws {RECOMMEND_DRAWS} "
                                      f"--seed {RECOMMEND_SEED}",
                           "recommendation": None, "refused": None}
    if report.profile is None or report.errors:
        out["refused"] = "the profile has errors; fix them first"
        return out
    if report.profile.dynamics is not None:
        try:
            return {**out, **_session_plan(report.profile, name)}
        except PwdsimError as exc:  # e.g. a progression whose target cannot be read
            out["refused"] = str(exc)
            return out
    try:
        rec = recommend(report.profile, load_settings(None), draws=RECOMMEND_DRAWS,
                        seed=RECOMMEND_SEED)
    except PwdsimError as exc:
        out["refused"] = str(exc)
        return out
    out["recommendation"] = recommendation_json(rec)
    return out


#: Profiles drawn for a session profile's plan on the page: each is solved exactly (its best
#: last-outcome rule takes about 0.1 s), so 20, against ``recommend``'s 100; the robot that
#: cannot see engagement (0.3 to 0.5 s a draw) on the first 3, against its 10.
SESSION_PLAN_DRAWS = 20
SESSION_PLAN_HIDDEN = 3


def _session_plan(profile: Any, name: str) -> dict[str, Any]:
    """A session profile's plan in plain words: ``pwdsim recommend NAME --draws N --seed 0``'s
    lines (one draw when its numbers are exact: every draw is the profile)."""
    from pwdsim.data.recommend_sessions import recommend_sessions
    from pwdsim.data.uncertain import counts_of
    from pwdsim.data.dynamics_draws import has_dynamics_ranges
    from pwdsim.profiles.ranges import has_ranges
    from pwdsim.report.recommend import session_recommendation_json, session_recommendation_lines
    from pwdsim.sim.settings_file import load_settings

    exact = (counts_of(profile) is None and not has_ranges(profile)
             and not has_dynamics_ranges(profile))
    draws = 1 if exact else SESSION_PLAN_DRAWS
    hidden = 1 if exact else SESSION_PLAN_HIDDEN
    rec = recommend_sessions(profile, load_settings(None), draws=draws, seed=RECOMMEND_SEED,
                             hidden_draws=hidden)
    return {"draws": draws, "command": f"pwdsim recommend {name} --draws {draws} --seed "
            f"{RECOMMEND_SEED}" + ("" if exact else f" --hidden-draws {hidden}"),
            "session": session_recommendation_json(rec),
            "session_lines": session_recommendation_lines(rec)}


# ---- the form ----------------------------------------------------------------------------------


def form_of(text: str) -> dict[str, Any] | None:
    """The form's values as written in ``text`` (each a string, ``None`` where absent), and
    its engagement levels; ``None`` when the text is not a YAML mapping (an editor must fix
    it first). A value that is a mapping or list where a value belongs is shown empty."""
    import yaml

    from pwdsim.profiles.yamlio import BoundedSafeLoader

    try:
        root = yaml.compose(text, Loader=BoundedSafeLoader)
    except (yaml.YAMLError, RecursionError):
        return None
    if not isinstance(root, yaml.MappingNode):
        return None

    def at(node: Any, path: tuple[str, ...]) -> Any:
        for key in path:
            if not isinstance(node, yaml.MappingNode):
                return None
            node = next((v for k, v in node.value if isinstance(k, yaml.ScalarNode)
                         and k.value == key), None)
        return node

    def value(path: tuple[str, ...]) -> str | None:
        node = at(root, path)
        return node.value if isinstance(node, yaml.ScalarNode) and node.tag != "tag:yaml.org,2002:null" else None

    responses = at(root, ("responses",))
    written = ([k.value for k, _ in responses.value if isinstance(k, yaml.ScalarNode)]
               if isinstance(responses, yaml.MappingNode) else [])
    levels = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in written]
    values = {".".join(path): value(path) for path in field_kinds(tuple(levels))}
    dynamics = next(((k, v) for k, v in root.value if isinstance(k, yaml.ScalarNode)
                     and k.value == "dynamics"), None)
    dynamics_text = None
    if dynamics is not None:  # shown read-only, as written
        lines = text.splitlines()
        dynamics_text = "\n".join(lines[dynamics[0].start_mark.line:dynamics[1].end_mark.line + 1])
    from pwdsim.profiles.check import RULES

    rows = []  # the dynamics rows as written: (path, outcome, difficulty or None)
    engagement = at(root, ("dynamics", "engagement"))
    if isinstance(engagement, yaml.MappingNode):
        for level in ENGAGEMENT_LEVELS:
            for outcome in TURN_OUTCOMES:
                node = at(engagement, (level, outcome))
                if not isinstance(node, yaml.MappingNode):
                    continue
                keys = [k.value for k, _ in node.value if isinstance(k, yaml.ScalarNode)]
                if any(k in DIFFICULTIES for k in keys):
                    rows += [{"path": f"dynamics.engagement.{level}.{outcome}.{d}", "level": level,
                              "outcome": outcome, "difficulty": d} for d in DIFFICULTIES]
                else:
                    rows.append({"path": f"dynamics.engagement.{level}.{outcome}", "level": level,
                                 "outcome": outcome, "difficulty": None})
        for row in rows:
            for nxt in ENGAGEMENT_LEVELS:
                values[f"{row['path']}.{nxt}"] = value((*row["path"].split("."), nxt))
    caregiver = at(root, ("caregiver",)) is not None or at(root, ("safety",)) is not None
    if caregiver:
        for path in caregiver_kinds():
            values[".".join(path)] = value(path)
    if dynamics is not None:
        for path in (("dynamics", "turns"), ("dynamics", "source"),
                     *(("dynamics", "start", nxt) for nxt in ENGAGEMENT_LEVELS)):
            values[".".join(path)] = value(path)
    sensors = []  # the sensors as written: their names, and a row per level of reads
    node = at(root, ("sensors",))
    if isinstance(node, yaml.MappingNode):
        for key, _ in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else None
            if not isinstance(name, str) or not _SENSOR_NAME.fullmatch(name):
                continue
            sensors.append({"name": name, "levels": list(levels)})
            for field_name in SENSOR_FIELDS:
                values[f"sensors.{name}.{field_name}"] = value(("sensors", name, field_name))
            for level in levels:
                for nxt in ENGAGEMENT_LEVELS:
                    values[f"sensors.{name}.reads.{level}.{nxt}"] = value(
                        ("sensors", name, "reads", level, nxt))
    return {"levels": levels, "values": values, "dynamics": dynamics is not None,
            "sensors": sensors,
            "dynamics_text": dynamics_text, "dynamics_rows": rows, "caregiver": caregiver,
            "cognitions": list(COGNITION_LEVELS), "rules": dict(RULES)}


def parse_edits(edits: Any) -> list[tuple[tuple[str, ...], str | None]]:
    """The request's ``edits`` (``{"responses.high.easy.relevant": "0.8", ...}``; ``null``
    removes a key) as ``(path, value)``; ``BadRequest`` for any other shape or an unknown
    field."""
    if edits is None:
        return []
    if not isinstance(edits, dict):
        raise BadRequest("'edits' must be an object of field: value")
    out = []
    for key, value in edits.items():
        path = tuple(key.split("."))
        if kind_of(path) is None:
            raise BadRequest(f"'{key[:60]}' is not a field of the form")
        if value is not None and not isinstance(value, str):
            raise BadRequest(f"the value of '{key[:60]}' must be text (or null to remove it)")
        out.append((path, None if value is None or value.strip() == "" else value))
    return out


def with_computed_none(edits: list[tuple[tuple[str, ...], str | None]],
                       form: dict[str, Any] | None) -> list[tuple[tuple[str, ...], str | None]]:
    """``edits`` and, for each cell whose relevant or irrelevant is edited and whose file
    writes ``none``, ``none`` rewritten as 1 - relevant - irrelevant (exactly, in decimals) so
    that the row still sums to 1; left as written when the numbers do not give one in [0, 1]
    (the checker then says what is wrong); removed when either is a range (``0.6..0.8``),
    since a range's row leaves none out (it is the rest)."""
    if form is None:
        return edits
    values = dict(form["values"])
    given = {path: value for path, value in edits}
    values.update({".".join(p): v for p, v in given.items()})
    extra = []
    cells = {p[:3] for p in given if p[0] == "responses" and p[3] in TYPED_OUTCOMES}
    for cell in sorted(cells):
        none_path = (*cell, "none")
        if none_path in given or form["values"].get(".".join(none_path)) is None:
            continue
        if any(".." in str(values.get(".".join((*cell, o))) or "") for o in TYPED_OUTCOMES):
            extra.append((none_path, None))  # a range: none is the rest, and left out
            continue
        try:
            rates = [Decimal(str(values[".".join((*cell, o))]).strip()) for o in TYPED_OUTCOMES]
        except (InvalidOperation, KeyError, TypeError):
            continue
        rest = 1 - sum(rates)
        if rest.is_finite() and 0 <= rest <= 1:
            extra.append((none_path, _decimal_text(rest)))
    return edits + extra


def _decimal_text(x: Decimal) -> str:
    """``0.1`` for Decimal('0.10'), ``0`` for Decimal('0.00'): the shortest plain form."""
    text = format(x.normalize(), "f")
    return "0" if text in ("-0", "0") else text


def edited_text(text: str, edits: Any) -> tuple[str, dict[str, Any] | None]:
    """``text`` with the request's ``edits`` applied (and ``none`` kept summing to 1), and the
    form of the result. ``BadRequest`` when the text cannot be edited as a form."""
    from pwdsim.serve.save import EditError, apply_edits

    parsed = parse_edits(edits)
    if not parsed:
        return text, form_of(text)
    form = form_of(text)
    try:
        new = apply_edits(text, with_computed_none(parsed, form), _Kinds(KINDS))
    except EditError as exc:
        raise BadRequest(str(exc)) from None
    return new, form_of(new)


def view(text: str, display: str, folder: Path) -> dict[str, Any]:
    """What the page shows for ``text``: the validation document, the form, and when the
    profile is valid the optimum per level (and ``none`` of each cell, computed)."""
    document, report = validation(text, display, folder)
    out: dict[str, Any] = {"text": text, "validation": document, "form": form_of(text),
                           "solutions": None, "none": None, "places": places(document)}
    if report.profile is not None and not report.errors:
        profile = report.profile
        out["solutions"] = solutions(profile)
        out["none"] = {f"responses.{level}.{d}": row[2] for level in profile.levels
                       for d, row in zip(DIFFICULTIES, profile.table(level))}
    return out


def places(document: dict[str, Any]) -> dict[str, str]:
    """Each diagnostic's place (``responses.low.easy.relevant``) as a clinician names it
    (``Low engagement, easy question, relevant answers``), for the page's messages."""
    from pwdsim.report.notation import place_name

    return {d["where"]: place_name(d["where"]) for f in document["files"]
            for d in f["diagnostics"]}


# ---- requests ----------------------------------------------------------------------------------


def _field(body: Any, name: str, kind: type, *, required: bool = True) -> Any:
    if not isinstance(body, dict):
        raise BadRequest("the request must be a JSON object")
    value = body.get(name)
    if value is None and not required:
        return None
    if not isinstance(value, kind) or isinstance(value, bool):
        what = {str: "text", int: "a whole number"}.get(kind, kind.__name__)
        raise BadRequest(f"'{name}' is missing or is not {what}")
    return value


def open_profile(folder: Path, body: Any) -> dict[str, Any]:
    """``{"path"}`` -> the file's text, its state (sha256, mtime) and ``view``."""
    from pwdsim.profiles.yamlio import decode_text

    from pwdsim.profiles.inputs import TooLarge

    name = _field(body, "path", str)
    path = resolve(folder, name)
    try:
        raw, state = read_profile(path, name)
        opened = {"path": name, "sha256": state.sha256, "mtime_ns": str(state.mtime_ns)}
    except TooLarge:  # not read; nothing to save over (its state matches no file's)
        raw, opened = None, {"path": name, "sha256": "", "mtime_ns": "0"}
    # mtime_ns as text: JavaScript's numbers hold 53 bits, and a time in nanoseconds needs 61
    try:
        if raw is None:
            raise PwdsimError("too large")
        text = decode_text(raw, name)
    except PwdsimError:  # too large, binary, not UTF-8: no form, validate's own messages
        from pwdsim.profiles.check import check_file, check_together
        from pwdsim.report.profiles import validation_json

        report = check_file(path, display=name)
        check_together([report])
        document = validation_json([report])
        return {**opened, "text": "", "validation": document, "form": None,
                "solutions": None, "none": None, "places": places(document)}
    return {**opened, **view(text, name, path.parent)}


def check(folder: Path, body: Any) -> dict[str, Any]:
    """``{"path", "text", "edits"}`` -> ``view`` of the text with the edits applied."""
    name = _field(body, "path", str)
    path = resolve(folder, name)
    new, _ = edited_text(_field(body, "text", str), body.get("edits"))
    return view(new, name, path.parent)


def save(folder: Path, body: Any) -> dict[str, Any]:
    """``{"path", "text", "edits", "sha256", "mtime_ns"}`` (as ``open`` gave them): write the text with the edits to
    the file, unless it changed on disk since it was opened (``Conflict``); -> ``open``'s
    answer for the file as saved."""
    from pwdsim.serve.save import ConflictError, FileState, save_text

    name = _field(body, "path", str)
    path = resolve(folder, name)
    text = _field(body, "text", str)
    mtime = _field(body, "mtime_ns", str)
    if not mtime.isdigit():
        raise BadRequest("'mtime_ns' must be the digits open gave")
    opened = FileState(_field(body, "sha256", str), int(mtime))
    new, _ = edited_text(text, body.get("edits"))
    try:
        save_text(path, new, opened, base=text)
    except ConflictError as exc:
        raise Conflict(str(exc)) from None
    return open_profile(folder, {"path": name})


def new_profile(folder: Path, body: Any) -> dict[str, Any]:
    """``{"name", "from"}``: write ``NAME.yaml`` as ``pwdsim new NAME --from FROM`` does
    (refused when it exists: ``Conflict``) -> ``open``'s answer for it."""
    from pwdsim.errors import AlreadyExists
    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.template import profile_template
    from pwdsim.results.atomic import write_atomic

    name = _field(body, "name", str)
    base = _field(body, "from", str)
    if not _NAME.fullmatch(name):
        raise BadRequest(f"'{name[:40]}' is not a valid profile name; {NAME_RULE}")
    from pwdsim.profiles.builtin import builtin_profiles, session_profiles

    if base not in {**builtin_profiles(), **session_profiles()}:
        raise BadRequest(f"'{base[:40]}' is not a built-in profile")
    path = resolve(folder, f"{name}.yaml")
    try:
        write_atomic(path, profile_template(name, load_profile(base)))
    except AlreadyExists:  # another write error (a full disk) is reported as what it is
        raise Conflict(f"{name}.yaml already exists in the served folder; choose another "
                       "name, or open it") from None
    return open_profile(folder, {"path": f"{name}.yaml"})


def care_plan_page(folder: Path, body: Any) -> dict[str, Any]:
    """``{"path", "text", "edits"}`` -> ``{"html"}``: ``pwdsim report``'s one-page plan of the
    text with the edits applied (``pwdsim.report.care_plan``, 1,000 draws with seed 0, as the
    page's recommendation); ``BadRequest`` when the profile has errors."""
    from pwdsim.report.care_plan import care_plan, plan_html
    from pwdsim.sim.settings_file import load_settings

    name, report = _edited_report(folder, body)
    if report.profile is None or report.errors:
        raise BadRequest("the profile has errors; fix them (each is shown beside its cell) "
                         "before making its plan")
    plan = care_plan(report.profile, load_settings(None), source_file=name,
                     draws=RECOMMEND_DRAWS, seed=RECOMMEND_SEED)
    return {"html": plan_html(plan)}


def paste(folder: Path, body: Any) -> dict[str, Any]:
    """``{"text"}``: a block copied from a spreadsheet -> ``{"rows", "notes"}``, each number
    as ``pwdsim import`` reads it (``pwdsim.data.spreadsheet.pasted_block``)."""
    from pwdsim.data.spreadsheet import pasted_block

    rows, notes = pasted_block(_field(body, "text", str))
    return {"rows": rows, "notes": notes}


# ---- training ----------------------------------------------------------------------------------


@dataclass
class TrainJob:
    """One "Train" press: the paper's experiment on the page's profile, in a thread."""

    done: int = 0
    total: int = 0
    state: str = "running"  # running, done or failed
    result: dict[str, Any] | None = None
    error: str | None = None
    messages: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"done": self.done, "total": self.total, "state": self.state,
                "result": self.result, "error": self.error}


def _edited_report(folder: Path, body: Any) -> tuple[str, Any]:
    """``{"path", "text", "edits"}`` -> the path as given and the check of the text with its
    edits applied, beside the folder's other profiles (as the page's form is checked)."""
    name = _field(body, "path", str)
    path = resolve(folder, name)
    new, _ = edited_text(_field(body, "text", str), body.get("edits"))
    return name, validation(new, name, path.parent)[1]


def train_job(folder: Path, body: Any, settings: Any) -> tuple[TrainJob, Any]:
    """``{"path", "text", "edits"}`` -> a ``TrainJob`` and the function that runs it (in a
    thread the app starts). ``BadRequest`` when the profile has errors: the page says to fix
    them first."""
    name, report = _edited_report(folder, body)
    if report.profile is None or report.errors:
        raise BadRequest("the profile has errors; fix them (each is shown beside its cell) "
                         "before training")
    job = TrainJob()

    def run() -> None:
        from pwdsim.report.runs import training_json
        from pwdsim.sim.experiment import train

        def progress(done: int, total: int) -> None:
            job.done, job.total = done, total

        try:
            result = train(report.profile, settings, workers=1, progress=progress,
                           chunk_size=TRAIN_CHUNK)
            job.result = training_json(result)
            job.state = "done"
        except PwdsimError as exc:
            job.error, job.state = str(exc), "failed"
        except Exception as exc:  # noqa: BLE001 -- a thread's death must reach the page
            job.error, job.state = f"training failed: {type(exc).__name__}: {exc}", "failed"

    return job, run


#: Replicas per progress report of the page's training (the engine's unit is larger).
TRAIN_CHUNK = 10
