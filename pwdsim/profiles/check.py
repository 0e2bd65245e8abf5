"""The profile checker: every problem in a file at once, and the paper's modelling rules.

Three layers, each reporting ``Diagnostic``s with the file, line and column:

1. reading the YAML strictly (``pwdsim.profiles.yamlio``);
2. the schema (``pwdsim.profiles.model``): types, ranges, sums, unknown or missing keys;
3. the paper's modelling rules (section II.B), errors unless a profile waives them:

   - ``difficulty-order`` (rule a): at each engagement level, a harder question never raises
     the relevant-response rate nor lowers the no-response rate;
   - ``engagement-order`` (rule b): at each difficulty, lower engagement never raises the
     response rate (relevant + irrelevant);

   and, across profiles checked together, between profiles of *different* cognition:

   - ``cognition-relevant`` (rule c): a lower cognition level never has a higher
     relevant-response rate at the same engagement and difficulty; an error only among
     profiles meant as one cohort (``cohort=True``, as the paper's four users are one), else a
     warning: a real person may answer better than the paper's illustrative users;
   - ``cognition-irrelevant`` (warning): irrelevant responses are expected to rise as cognition
     falls, except for the most severe level; the paper's own tables break this (mci against
     moderate at low engagement), so it only warns.

   Every rule can be waived, with the reason, under the profile's ``waivers:``.

Two profiles of the same ``name:`` checked together are an error (``duplicate_names``), as they
are for the commands that simulate: their results could not be told apart.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from pwdsim.errors import ProfileError
from pwdsim.profiles.diagnostics import (
    Diagnostic,
    Positions,
    dotted,
    from_validation_error,
)
from pwdsim.profiles.caregiver import caregiver_rules
from pwdsim.profiles.ranges import has_ranges, range_rules
from pwdsim.profiles.sensors import sensor_rules
from pwdsim.profiles.sessions import dynamics_rules
from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES, ENGAGEMENT_LEVELS

#: Rates are compared with this slack, so that 0.3 written as 0.1 + 0.2 is not a violation.
ORDER_TOLERANCE = 1e-9

#: The rules a profile may waive, and what each says (a waiver names one, with its reason).
RULES = {
    "difficulty-order": "harder questions never raise the relevant-response rate nor lower the "
    "no-response rate (the paper's third rule)",
    "engagement-order": "lower engagement never raises the response rate, relevant + irrelevant "
    "(the paper's second rule)",
    "cognition-relevant": "lower cognition never has a higher relevant-response rate at the same "
    "engagement and difficulty (the paper's first rule; an error within a cohort)",
    "cognition-irrelevant": "irrelevant responses rise as cognition falls, except for the most "
    "severe level (the paper's expectation, which its own tables break)",
}

@dataclass
class Report:
    """What checking one file found: the profile (if it could be built) and every diagnostic."""

    file: str
    profile: Any = None
    diagnostics: list[Diagnostic] = field(default_factory=list)
    positions: Positions = field(default_factory=Positions)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "warning"]

    def status(self, strict: bool = False) -> str:
        """``error``, ``warning`` or ``ok``; with ``strict``, warnings count as errors."""
        if self.errors or (strict and self.warnings):
            return "error"
        return "warning" if self.warnings else "ok"


def check_data(data: Any, positions: Positions, file: str, folder: Path | None = None,
               load: Callable[[Any], Any] | None = None) -> Report:
    """Check an already-parsed profile document: schema, then rules a and b. ``folder``: the
    file's folder, where a relative progression target is looked up; ``load``: how that target
    is loaded (``load_profile`` by default; a replay passes the recorded target's)."""
    from pydantic import ValidationError

    from pwdsim.profiles.model import Profile

    report = Report(file, positions=positions)
    if not isinstance(data, dict):
        kind = "a list" if isinstance(data, list) else "a single value"
        report.diagnostics.append(
            Diagnostic(file, *positions.of_value(()), "error", "",
                       f"the top level is {kind}; a profile is a mapping of keys "
                       "(name:, cognition:, responses:)")
        )
        return report
    try:
        report.profile = Profile.model_validate(data)
    except ValidationError as exc:
        report.diagnostics += from_validation_error(
            exc, file=file, data=data, positions=positions, model=Profile
        )
        return report
    report.diagnostics += _single_profile_rules(report.profile, positions, file)
    report.profile.set_folder(folder)
    report.diagnostics += dynamics_rules(report.profile, positions, file, folder,
                                         load or load_profile)
    report.diagnostics += sensor_rules(report.profile, positions, file)
    report.diagnostics += caregiver_rules(report.profile, positions, file)
    return report


def check_file(path: Path | str, *, display: str | None = None) -> Report:
    """Read and check one profile file. Never raises for a problem in the file."""
    from pwdsim.profiles.builtin import builtin_profiles
    from pwdsim.profiles.yamlio import NO_SUCH_FILE, read_yaml

    name = display or str(path)
    try:
        data, positions = read_yaml(path, display=name)
    except ProfileError as exc:
        diagnostics = exc.diagnostics
        if diagnostics[0].message == NO_SUCH_FILE:
            names = ", ".join(builtin_profiles())
            diagnostics = [replace(diagnostics[0], message=f"{NO_SUCH_FILE}, or give a built-in "
                                   f"profile name: {names}")]
        return Report(name, diagnostics=diagnostics)
    return check_data(data, positions, name, Path(path).parent)


def check_text(text: str, display: str, folder: Path | None = None) -> Report:
    """Check a profile's ``text`` as ``check_file`` checks a file holding it named ``display``
    in ``folder`` (where the ``dynamics`` section's files are looked up): the same decoding,
    YAML reading, schema and rules. What a face (the ``pwdsim serve`` page) checks as a person
    types, before anything is saved. Never raises for a problem in the text."""
    from pwdsim.profiles.yamlio import decode_text, parse_yaml

    try:
        data, positions = parse_yaml(decode_text(text.encode("utf-8", "surrogatepass"), display),
                                     display)
    except ProfileError as exc:
        return Report(display, diagnostics=exc.diagnostics)
    return check_data(data, positions, display, folder)


def check_together(reports: Sequence[Report], *, cohort: bool = False) -> None:
    """Apply the across-profile rules to the valid profiles among ``reports``, in place.

    A name given twice is an error. The cognition rules compare each pair of profiles of
    different cognition: ``cognition-relevant`` is an error with ``cohort`` (the profiles are
    meant as one cohort, as the paper's four users are) and a warning without;
    ``cognition-irrelevant`` is a warning. A rule the lower profile waives is reported once, as
    ``waived`` with its reason, instead of at each cell.
    """
    valid = [r for r in reports if r.profile is not None]
    named = [(r.file, r.profile.name, r.positions.of_value(("name",))) for r in valid]
    for i, diagnostic in duplicate_names(named):
        valid[i].diagnostics.append(diagnostic)
    for lower in valid:
        waivers = lower.profile.waivers
        waived: set[str] = set()
        for higher in valid:
            for path, rule, message in _cognition_findings(lower.profile, higher.profile):
                if rule in waivers:
                    waived.add(rule)
                    continue
                severity = "error" if cohort and rule == "cognition-relevant" else "warning"
                lower.diagnostics.append(_rule_diag(lower, path, severity, rule, message))
        for rule in sorted(waived):
            lower.diagnostics.append(_rule_diag(lower, ("waivers", rule), "waived", rule,
                                                f"rule waived: {waivers[rule]}"))
    for report in reports:
        report.diagnostics.sort(key=lambda d: (d.line, d.col))


def _cognition_findings(lower: Any, higher: Any) -> Iterable[tuple[tuple[str, ...], str, str]]:
    """``(path, rule, message)`` for each cell where ``lower`` breaks a cognition rule against
    ``higher``; nothing unless ``lower``'s cognition is strictly lower than ``higher``'s."""
    rank = {c: i for i, c in enumerate(COGNITION_LEVELS)}
    if rank[lower.cognition] <= rank[higher.cognition]:
        return
    for level in [lvl for lvl in lower.levels if lvl in higher.levels]:
        for difficulty in DIFFICULTIES:
            mine = lower.level(level).rates(difficulty)
            theirs = higher.level(level).rates(difficulty)
            cell = ("responses", level, difficulty)
            # ranges: a finding only when no numbers inside the two cells' ranges keep the rule
            m_rel, t_rel = mine.relevant_range, theirs.relevant_range
            if m_rel.low > t_rel.high + ORDER_TOLERANCE:
                yield ((*cell, "relevant"), "cognition-relevant",
                       f"relevant rate {_shown(m_rel)} is higher than {_shown(t_rel)} of "
                       f"{_who(higher)}, whose cognition is higher; the paper expects "
                       f"{lower.cognition} to respond relevantly no more often")
            m_irr, t_irr = mine.irrelevant_range, theirs.irrelevant_range
            if (lower.cognition != COGNITION_LEVELS[-1]
                    and m_irr.high < t_irr.low - ORDER_TOLERANCE):
                yield ((*cell, "irrelevant"), "cognition-irrelevant",
                       f"irrelevant rate {_shown(m_irr)} is lower than {_shown(t_irr)} "
                       f"of {_who(higher)}; the paper expects irrelevant responses to rise as "
                       "cognition falls")


def _shown(written: Any) -> str:
    """``0.7``, or ``0.6..0.8`` for a range: a rate in a message."""
    return f"{written.low:g}" if written.width == 0 else f"{written.low:g}..{written.high:g}"


def duplicate_names(
    entries: Sequence[tuple[str, str, tuple[int, int]]],
) -> list[tuple[int, Diagnostic]]:
    """An error for each profile whose name an earlier one already has, with its index.

    ``entries`` are ``(file, name, (line, col) of its name:)`` in the order given. Two profiles
    of one name cannot be told apart in a table, a figure or a result file, so every command
    that takes several refuses them; the message names both files and both lines.
    """
    first: dict[str, tuple[str, int]] = {}
    found = []
    for i, (file, name, (line, col)) in enumerate(entries):
        if name not in first:
            first[name] = (file, line)
            continue
        other, other_line = first[name]
        if other == file:
            message = f"the profile '{name}' is given twice; give each profile once"
        else:
            message = (f"'{name}' is also the name of {other} (line {other_line}); give each "
                       "profile its own name, or their results cannot be told apart")
        found.append((i, Diagnostic(file, line, col, "error", "name", message)))
    return found


def _who(profile: Any) -> str:
    """``mci`` or ``alice (mci)``: a profile named in a message, its cognition once."""
    if profile.name == profile.cognition:
        return profile.name
    return f"{profile.name} ({profile.cognition})"


def expand(paths: Iterable[str | Path]) -> list[tuple[Path, str]]:
    """The files to check for command-line arguments: paths, folders (their ``*.yaml`` and
    ``*.yml``), or built-in names. Each with the name to show. Order kept, repeats dropped."""
    from pwdsim.profiles.builtin import resolve_profile

    out: list[tuple[Path, str]] = []
    seen: set[Path] = set()
    for spec in paths:
        path = resolve_profile(spec)
        try:
            is_dir = path.is_dir()
        except (OSError, ValueError):  # a name the system refuses: reading it says why
            is_dir = False
        files = sorted([*path.glob("*.yaml"), *path.glob("*.yml")]) if is_dir else [path]
        for file in files:
            try:
                key = file.resolve() if file.exists() else file
            except (OSError, ValueError):
                key = file
            if key not in seen:
                seen.add(key)
                out.append((file, str(file)))
    return out


def check_paths(paths: Iterable[str | Path], *, cohort: bool = False) -> list[Report]:
    """Check every file the arguments name, then the across-profile rules among them (errors
    with ``cohort``, see ``check_together``). Only the files named are compared."""
    reports = [check_file(path, display=name) for path, name in expand(paths)]
    check_together(reports, cohort=cohort)
    return reports


def validate(paths: Iterable[str | Path] | None = None, *, all_profiles: bool = False,
             cohort: bool = False) -> list[Report]:
    """``pwdsim validate``: ``check_paths`` of the files given, with every built-in profile
    too when ``all_profiles``; with none given, ``./users`` if it exists, else the built-in
    profiles. Raises ``PwdsimError`` when the paths hold no profile file at all."""
    from pwdsim.errors import PwdsimError
    from pwdsim.profiles.builtin import builtin_profiles

    paths = list(paths or [])
    if all_profiles:
        paths += builtin_profiles().values()
    elif not paths:
        paths = ["users"] if Path("users").is_dir() else list(builtin_profiles().values())
    reports = check_paths(paths, cohort=cohort)
    if not reports:
        raise PwdsimError(f"no *.yaml or *.yml files in {', '.join(map(str, paths))}")
    return reports


def load_profile(spec: Any):
    """A validated ``Profile`` from a path, a built-in name, or an already-loaded ``Profile``.

    Raises ``ProfileError`` with every error found. Warnings are not errors here.
    """
    from pwdsim.profiles.builtin import resolve_profile
    from pwdsim.profiles.model import Profile

    if isinstance(spec, Profile):
        return spec
    path = resolve_profile(spec)
    report = check_file(path, display=str(path) if Path(str(spec)).exists() else str(spec))
    if report.errors:
        raise ProfileError(report.errors)
    return report.profile


def _single_profile_rules(profile: Any, pos: Positions, file: str) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    report = Report(file, profile=profile, positions=pos)
    waived: set[str] = set()

    def flag(path: tuple[str, ...], rule: str, message: str) -> None:
        if rule in profile.waivers:
            waived.add(rule)
            return
        found.append(_rule_diag(report, path, "error", rule, message))

    if has_ranges(profile):
        found += _range_rules(profile, flag, pos, file)
    else:
        _point_rules(profile, flag)
    for rule in sorted(waived):
        found.append(_rule_diag(report, ("waivers", rule), "waived", rule,
                                f"rule waived: {profile.waivers[rule]}"))
    found += _provenance_checks(profile, pos, file)
    return found


def _point_rules(profile: Any, flag: Callable[[tuple[str, ...], str, str], None]) -> None:
    """Rules a and b on a profile of single numbers: each compared pair of cells."""
    for level in profile.levels:
        rates = [profile.level(level).rates(d) for d in DIFFICULTIES]
        for easier, harder, r_easy, r_hard in zip(DIFFICULTIES, DIFFICULTIES[1:], rates, rates[1:]):
            if r_hard.relevant > r_easy.relevant + ORDER_TOLERANCE:
                flag(("responses", level, harder, "relevant"), "difficulty-order",
                     f"relevant rate {r_hard.relevant:g} is higher than {r_easy.relevant:g} for "
                     f"{easier} questions; a harder question should not be answered relevantly "
                     "more often")
            if r_hard.no_response < r_easy.no_response - ORDER_TOLERANCE:
                flag(("responses", level, harder), "difficulty-order",
                     f"no-response rate {r_hard.no_response:g} is lower than "
                     f"{r_easy.no_response:g} for {easier} questions; a harder question should "
                     "not go unanswered less often")
    for difficulty in DIFFICULTIES:
        present = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in profile.levels]
        for more, less in zip(present, present[1:]):
            a = profile.level(more).rates(difficulty)
            b = profile.level(less).rates(difficulty)
            if b.relevant + b.irrelevant > a.relevant + a.irrelevant + ORDER_TOLERANCE:
                flag(("responses", less, difficulty), "engagement-order",
                     f"response rate (relevant + irrelevant) {b.relevant + b.irrelevant:g} is "
                     f"higher than {a.relevant + a.irrelevant:g} at {more} engagement; lower "
                     "engagement should not bring more responses")


def _rule_diag(report: Report, path: tuple[str, ...], severity: str, rule: str,
               message: str) -> Diagnostic:
    line, col = report.positions.of_value(path)
    hint = ""
    if severity == "error":
        hint = f" [rule {rule}; if this is intended, waive it under 'waivers:' with the reason]"
    elif severity != "waived":
        hint = f" [rule {rule}]"
    return Diagnostic(report.file, line, col, severity, dotted(path), message + hint, rule)


def _range_rules(profile: Any, flag: Callable[[tuple[str, ...], str, str], None],
                 pos: Positions, file: str) -> list[Diagnostic]:
    """Rules a and b on a profile with ranges (``pwdsim.profiles.ranges``), and the warning
    that every command but ``recommend`` runs the ranges' midpoints."""
    found = []
    for path, rule, message in range_rules(profile, set(profile.waivers)):
        if rule is None:
            line, col = pos.of_value(path)
            found.append(Diagnostic(file, line, col, "error", dotted(path), message))
        else:
            flag(path, rule, message)
    broken: list[str] = []
    _point_rules(profile, lambda path, rule, message: broken.append(
        f"{dotted(path[1:])} ({rule})"))
    note = (f"; the midpoints break a rule at {', '.join(broken[:3])}, so those commands run a "
            "person the rules exclude: narrow the ranges there" if broken else "")
    line, col = pos.of_key(("responses",))
    found.append(Diagnostic(
        file, line, col, "warning", "responses",
        "this profile gives ranges: pwdsim recommend draws profiles from them; every other "
        "command runs one point, the midpoint of each range (both scaled down if they sum over "
        "1), no response the rest" + note))
    return found


def _provenance_checks(profile: Any, pos: Positions, file: str) -> list[Diagnostic]:
    """Counts of a fitted profile only for the levels it has."""
    provenance = getattr(profile, "provenance", None)
    if provenance is None:
        return []
    found = []
    for level in provenance.counts:
        if level not in profile.levels:
            line, col = pos.of_key(("provenance", "counts", level))
            found.append(Diagnostic(
                file, line, col, "error", f"provenance.counts.{level}",
                f"counts for {level} engagement, which the profile's responses do not have; "
                "add that level to responses or remove its counts"))
    return found
