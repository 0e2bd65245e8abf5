"""``pwdsim report``: a one-page plan of a profile for the care team."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    ExperimentOption,
    ProfileArgument,
    _fail,
    _reports_errors,
    app,
)


@app.command(short_help="A one-page plan for the care team (HTML, and PDF with Chromium).")
@_reports_errors
def report(
    profile: ProfileArgument,
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="FILE", help="The HTML page to write. Default: NAME.html, NAME the "
        "profile's name.", show_default=False)] = None,
    pdf: Annotated[bool, typer.Option(
        "--pdf", help="Also print it to a PDF beside it (FILE with .pdf), with the installed "
        "Chromium.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Replace the files if they exist.")] = False,
    experiment: ExperimentOption = None,
) -> None:
    """Write a one-page plan of PROFILE for the care team: the person, what the robot will do at
    each engagement level in plain words, how settled that is, the charts, where the numbers
    come from and the date, as one self-contained HTML page that prints on one A4 page
    (docs/care-plan.md)."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.care_plan import care_plan, plan_html, print_pdf
    from pwdsim.results.atomic import write_atomic
    from pwdsim.sim.settings_file import load_settings

    loaded = load_profile(profile)
    target = out if out is not None else Path(f"{loaded.name}.html")
    page = plan_html(care_plan(loaded, load_settings(experiment), source_file=Path(profile).name
                               if Path(profile).suffix in (".yaml", ".yml") else None))
    pdf_path = target.with_suffix(".pdf")
    if pdf and pdf_path.exists() and not force:
        _fail(f"error: {pdf_path} already exists; choose another --out, or pass --force to "
              "replace it")
        raise typer.Exit(1)
    write_atomic(target, page, overwrite=force)
    _fail(f"wrote {target}")
    if pdf:
        print_pdf(page, pdf_path)
        _fail(f"wrote {pdf_path}")
