"""``pwdsim sensors``: how accurate a sensor of engagement must be, and when it pays.

(``pwdsim solve`` on a profile with a ``sensors`` section reports what each of its sensors is
worth.)"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    ExperimentOption,
    ForceOption,
    JsonOption,
    ProfileArgument,
    _fail,
    _print_json,
    _progress,
    _reports_errors,
    app,
    stdout,
)


def _between(text: str | None, levels: int) -> tuple[float, float]:
    if text is None:
        return round(1.0 / levels + 0.005, 2) if levels > 1 else 1.0, 1.0
    parts = text.split("..")
    try:
        if len(parts) == 1:
            value = float(parts[0])
            return value, value
        if len(parts) == 2:
            return float(parts[0]), float(parts[1])
    except ValueError:
        pass
    raise typer.BadParameter(f"{text[:40]!r} is not an accuracy or a range of them; write "
                             "0.34..1.0 (or one number)", param_hint="--accuracy")


@app.command(short_help="How accurate a sensor of engagement must be, and when it pays.")
@_reports_errors
def sensors(
    profile: ProfileArgument,
    accuracy: Annotated[Optional[str], typer.Option(
        "--accuracy", metavar="LOW..HIGH", help="The accuracies of the curve: the probability "
        "the sensor reads the true level. Default: just above a guess (1/levels) to 1.",
        show_default=False)] = None,
    steps: Annotated[int, typer.Option("--steps", metavar="N", min=1, max=200,
                                       help="Accuracies on the curve, evenly spaced.")] = 15,
    cost: Annotated[float, typer.Option("--cost", metavar="C", min=0.0,
                                        help="Reward points a reading costs.")] = 0.0,
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="FIG", help="Also draw the curve, its bounds as a band: a .png, .svg "
        "or .pdf file (the plot extra).", show_default=False)] = None,
    force: ForceOption = False,
    experiment: ExperimentOption = None,
    as_json: JsonOption = False,
) -> None:
    """The hidden optimum with a symmetric sensor (right with probability a, wrong readings
    shared evenly) against a, read at every turn and on request: the accuracy needed for 50%
    and 90% of the value of perfect sensing, and the break-even cost of a reading."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.sensing import curve_json, curve_view
    from pwdsim.sim.exact.worth import accuracies_between, profile_accuracy_curve
    from pwdsim.sim.settings_file import load_settings

    settings = load_settings(experiment)
    loaded = load_profile(profile)
    if out is not None:  # before the solves: a figure that cannot be written is said first
        from pwdsim.errors import ResultsError
        from pwdsim.report.figures import figure_format, require_matplotlib

        figure_format(out)
        require_matplotlib()
        if out.exists() and not force:
            raise ResultsError(f"{out} already exists; choose another name, or pass --force to "
                               "replace it")
    low, high = _between(accuracy, len(loaded.levels))
    with _progress(as_json, f"accuracy curve of {loaded.name[:30]}") as progress:
        curve = profile_accuracy_curve(loaded, settings, accuracies_between(low, high, steps),
                                       cost, progress=progress)
    if out is not None:
        from pwdsim.report.figures import save_figure
        from pwdsim.report.figures_sensing import curve_figure

        save_figure(curve_figure(loaded, curve), out, overwrite=force)
        _fail(f"wrote {out}")
    if as_json:
        _print_json(curve_json(curve))
    else:
        stdout.print(curve_view(loaded, curve))
