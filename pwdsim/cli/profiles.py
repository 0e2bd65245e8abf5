"""Commands on profiles: validate, show, import, schema, new."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    JsonOption,
    _fail,
    _print_json,
    _reports_errors,
    app,
    stdout,
)


@app.command(short_help="Check profiles: every problem, with its file, line and column.")
@_reports_errors
def validate(
    paths: Annotated[
        Optional[list[str]],
        typer.Argument(help="Profile files, folders of *.yaml/*.yml, or built-in names. "
                       "Default: ./users if it exists, else the built-in profiles.",
                       show_default=False),
    ] = None,
    strict: Annotated[bool, typer.Option("--strict", help="Treat warnings as errors.")] = False,
    cohort: Annotated[bool, typer.Option(
        "--cohort", help="The profiles given are one cohort, as the paper's four users are: a lower "
        "cognition answering relevantly more often than a higher one is an error, not a warning "
        "(docs/profiles.md, Cohorts).")] = False,
    all_profiles: Annotated[bool, typer.Option(
        "--all", help="Check every built-in profile too, beside the files given, and compare "
        "them with each other.")] = False,
    as_json: JsonOption = False,
) -> None:
    """Check user profiles: every problem, with its file, line and column."""
    from pwdsim.profiles.check import validate as check_given
    from pwdsim.profiles.inputs import capped
    from pwdsim.report.profiles import validation_json, validation_summary

    if any(_is_policy(p) for p in paths or []):  # policy files: checked as policies
        from pwdsim.cli.robot import validate_policies

        failed = validate_policies([p for p in paths if _is_policy(p)], as_json)
        paths = [p for p in paths if not _is_policy(p)]
        if not paths:
            raise typer.Exit(1 if failed else 0)
    reports = check_given(paths, all_profiles=all_profiles, cohort=cohort)
    for report in reports:  # at most MAX_MESSAGES lines a file, then a count of the rest
        for line in capped([d.format() for d in report.diagnostics
                            if d.severity != "waived" or not as_json]):
            _fail(line)
    if as_json:
        _print_json(validation_json(reports, strict))
    else:
        stdout.print(validation_summary(reports, strict))
    if any(r.status(strict) == "error" for r in reports):
        raise typer.Exit(1)


@app.command(short_help="Show a profile's response probabilities, or a policy file.")
@_reports_errors
def show(
    profile: Annotated[str, typer.Argument(metavar="PROFILE", help="A profile file or a built-in "
                                           "name; or a policy file (NAME.policy.json).")],
    as_json: JsonOption = False,
    on: Annotated[Optional[str], typer.Option(
        "--profile", metavar="PROFILE", help="With a policy file: its exact expected session "
        "return on this profile.", show_default=False)] = None,
    as_csv: Annotated[bool, typer.Option(
        "--csv", help="Print the response table as CSV, as pwdsim import reads it.")] = False,
) -> None:
    """Show a profile's response probabilities as the paper prints them (or a policy file)."""
    if _is_policy(profile):
        from pwdsim.cli.robot import show_policy

        return show_policy(profile, on, as_json)
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.profiles import profile_json, profile_tables

    loaded = load_profile(profile)
    if as_csv:
        from pwdsim.data.spreadsheet import table_csv

        sys.stdout.write(table_csv(loaded))
        return
    if as_json:
        _print_json(profile_json(loaded))
        return
    for table in profile_tables(loaded):
        stdout.print(table)


@app.command(name="import", short_help="Turn a spreadsheet's response table into a profile.")
@_reports_errors
def import_(
    table: Annotated[Path, typer.Argument(metavar="TABLE", help="A CSV file (or .xlsx, .ods): columns engagement, "
                                          "difficulty, relevant, irrelevant and optionally none.",
                                          show_default=False)],
    name: Annotated[str, typer.Option("--name", metavar="NAME", help="The profile's name.",
                                      show_default=False)],
    cognition: Annotated[str, typer.Option(
        "--cognition", metavar="LEVEL", help="The person's cognition: unimpaired, mci, moderate "
        "or severe.", show_default=False)],
    out: Annotated[Path, typer.Option("--out", metavar="FILE", help="Where to write the profile.",
                                      show_default=False)],
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
    waive: Annotated[Optional[list[str]], typer.Option(
        "--waive", metavar="'RULE: REASON'", help="Waive a rule this person really breaks, "
        "with the reason, kept in the file under waivers: (repeat for several rules).",
        show_default=False)] = None,
) -> None:
    """Turn a spreadsheet's response table (CSV, or .xlsx/.ods with the spreadsheet extra) into
    a commented profile that validates (docs/data.md)."""
    from pwdsim.data.spreadsheet import import_table, parse_waivers
    from pwdsim.results.atomic import write_atomic

    imported = import_table(table, name, cognition, out=out, waivers=parse_waivers(waive or []))
    write_atomic(out, imported.text, overwrite=force)
    for note in imported.notes:
        _fail(f"note: {note}")
    _fail(f"wrote {out}; check it with: pwdsim validate {out}")


@app.command(short_help="Print the JSON Schema of the profile format, for editors.")
@_reports_errors
def schema(
    policy: Annotated[bool, typer.Option("--policy", help="The policy file's schema instead "
                                         "(docs/robot.md).")] = False,
) -> None:
    """Print the JSON Schema (draft-07) of the profile format, for editors."""
    if policy:
        from pwdsim.policy.schema import policy_schema_text

        sys.stdout.write(policy_schema_text())
        return
    from pwdsim.profiles.schema import profile_schema_text

    sys.stdout.write(profile_schema_text())


def _is_policy(path) -> bool:
    """A policy file (``*.json``) given where a profile is expected."""
    return str(path).lower().endswith(".json")


@app.command()
@_reports_errors
def new(
    name: Annotated[str, typer.Argument(metavar="NAME", help="The new profile's name; it is written "
                                        "to NAME.yaml.")],
    base: Annotated[
        Optional[str],
        typer.Option("--from", metavar="PROFILE", help="Start from this profile's numbers (file or "
                     "built-in name). "
                     "Default: the built-in 'moderate'.", show_default=False),
    ] = None,
    out: Annotated[
        Optional[Path],
        typer.Option("--out", metavar="FILE", help="Where to write it. Default: NAME.yaml here.",
                     show_default=False),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
    dynamics: Annotated[bool, typer.Option(
        "--dynamics", help="Add a commented dynamics section: sessions of several turns in "
        "which engagement changes (docs/sessions.md). A profile made --from one with sessions "
        "has its section without this.")] = False,
    sensors: Annotated[bool, typer.Option(
        "--sensors", help="Add a commented sensors section: a camera that reads engagement at "
        "every turn (docs/sensing.md); it brings a dynamics section with it.")] = False,
    caregiver: Annotated[bool, typer.Option(
        "--caregiver", help="Add commented caregiver and safety sections (and dynamics): a "
        "call the robot can make, and limits a session must keep (docs/caregiver.md).")] = False,
) -> None:
    """Write a commented profile to start from; it validates as written."""
    from pwdsim.profiles.template import new_profile
    from pwdsim.results.atomic import write_atomic

    text = new_profile(name, base, dynamics=True if dynamics else None,
                       sensors=True if sensors else None, caregiver=caregiver)
    target = out or Path(f"{name}.yaml")
    write_atomic(target, text, overwrite=force)
    _fail(f"wrote {target}; edit it, then run: pwdsim validate {target}")
