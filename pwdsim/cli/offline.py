"""Commands on logs with propensities: evaluate a policy off-policy, plan a study, improve
the policy in use safely (docs/evaluate.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from pwdsim.cli.app import JsonOption, _print_json, _reports_errors, app, stdout

DeltaOption = Annotated[float, typer.Option(
    "--delta", metavar="X", help="The lower bounds hold with probability 1 - X.")]
ModelOption = Annotated[Optional[str], typer.Option(
    "--model", metavar="PROFILE|fit", help="A model for the doubly robust estimates: a "
    "profile (file or built-in name), or 'fit' to fit one from the log (cross-fitted). "
    "Default: none (importance sampling only).", show_default=False)]
LoggedOption = Annotated[Optional[Path], typer.Option(
    "--logged", metavar="FILE", help="The logging policy's file (default: ID.policy.json "
    "beside the log, ID from its policy column): its whole distributions pool the weights "
    "across rates and check the candidate's support.", show_default=False)]


@app.command(short_help="A policy's value from logs, with a bound that holds.")
@_reports_errors
def evaluate(
    log: Annotated[Optional[Path], typer.Argument(
        metavar="LOG", help="A session log with propensities (docs/logs.md, docs/robot.md).",
        show_default=False)] = None,
    policy: Annotated[Path, typer.Option(
        "--policy", metavar="FILE", help="The candidate policy file.",
        show_default=False)] = ...,  # type: ignore[assignment]
    model: ModelOption = None,
    logged: LoggedOption = None,
    delta: DeltaOption = 0.05,
    plan: Annotated[bool, typer.Option(
        "--plan", help="Before a study: the sessions to log under --baseline for the bound to "
        "certify the candidate's gain, by simulation on --profile.")] = False,
    baseline: Annotated[Optional[Path], typer.Option(
        "--baseline", metavar="FILE", help="--plan: the exploring policy the study will log "
        "under.", show_default=False)] = None,
    profile: Annotated[Optional[str], typer.Option(
        "--profile", metavar="PROFILE", help="--plan: the simulated person.",
        show_default=False)] = None,
    bootstrap: Annotated[int, typer.Option(
        "--bootstrap", metavar="N", help="Add the percentile bootstrap's lower bounds from N "
        "resamples (an assumption: see docs/evaluate.md). 0: none.")] = 0,
    studies: Annotated[int, typer.Option(
        "--studies", metavar="N", help="--plan: simulated studies per size.")] = 200,
    seed: Annotated[int, typer.Option("--seed", metavar="N", help="The root seed of the "
                                      "bootstrap or of --plan's studies.")] = 0,
    as_json: JsonOption = False,
) -> None:
    """The candidate policy's expected session return estimated from a log written under
    another policy: importance sampling (plain and pooled across rates), weighted, and doubly
    robust with --model; each with a 95% interval and a (1 - delta) lower bound that assumes
    no normality; the gain over the policy in use, its own value and a verdict. With --plan,
    how many sessions a study needs instead (docs/evaluate.md)."""
    from pwdsim.errors import SettingsError

    if plan:
        if baseline is None or profile is None:
            raise SettingsError("--plan needs --baseline FILE and --profile PROFILE")
        from pwdsim.offline.plan import plan_study
        from pwdsim.report.evaluate import plan_json, plan_view

        result = plan_study(policy, baseline, profile, delta=delta, studies=studies, seed=seed)
        if as_json:
            _print_json(plan_json(result))
            return
        stdout.print(plan_view(result))
        return
    if log is None:
        raise SettingsError("give the LOG to evaluate (or --plan to plan a study)")
    from pwdsim.offline.from_log import evaluate_log
    from pwdsim.report.evaluate import evaluation_json, evaluation_view

    result = evaluate_log(log, policy, model=model, delta=delta, logged_policy=logged,
                          bootstrap=bootstrap, seed=seed)
    if as_json:
        _print_json(evaluation_json(result))
        return
    stdout.print(evaluation_view(result))


@app.command(short_help="A safer better policy from a log (SPIBB).")
@_reports_errors
def improve(
    log: Annotated[Path, typer.Argument(metavar="LOG", help="A session log with propensities, "
                                        "written under --baseline.", show_default=False)],
    baseline: Annotated[Path, typer.Option(
        "--baseline", metavar="FILE", help="The policy file that wrote the log.",
        show_default=False)] = ...,  # type: ignore[assignment]
    out: Annotated[Path, typer.Option(
        "--out", metavar="FILE", help="The new policy file to write (NAME.policy.json).",
        show_default=False)] = ...,  # type: ignore[assignment]
    threshold: Annotated[int, typer.Option(
        "--threshold", metavar="N", help="Pairs (observation, action) seen fewer times keep "
        "the baseline's probability.")] = 20,
    delta: DeltaOption = 0.05,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing --out file.")] = False,
    as_json: JsonOption = False,
) -> None:
    """Safe policy improvement (Pi_b-SPIBB, Laroche et al. 2019) on the model fitted from the
    log: where an (observation, action) pair was seen fewer than --threshold times, the new
    policy keeps the baseline's probabilities; elsewhere it does what the fitted model says
    earns most. Prints the estimated gain and its lower bound (evaluate's) and writes a
    policy file the robot runtime loads (docs/evaluate.md)."""
    from pwdsim.offline.improve_log import improve_log
    from pwdsim.report.evaluate import improvement_json, improvement_view
    from pwdsim.results.atomic import write_atomic

    result = improve_log(log, baseline, threshold=threshold, delta=delta,
                         policy_id=out.name.removesuffix(".json").removesuffix(".policy"))
    write_atomic(out, result.text, overwrite=force)
    if as_json:
        _print_json(improvement_json(result, out))
        return
    stdout.print(improvement_view(result, out))
