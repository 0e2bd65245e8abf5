"""The accuracy curve of ``pwdsim sensors`` as a figure (matplotlib, the ``plot`` extra):
the optimum against the sensor's accuracy, read at every turn and on request, each curve its
certified interval drawn as a band, from the blind robot's value to the oracle's (dotted).

Gids: ``curve:every-turn``, ``curve:on-request``, ``band:every-turn``, ``band:on-request``,
``none`` and ``perfect``, so that tests can find them."""

from __future__ import annotations

from typing import Any

from pwdsim.report.figures import PALETTE, require_matplotlib


def curve_figure(profile: Any, curve: Any):
    """The figure of ``curve`` (an ``AccuracyCurve``) for ``profile``."""
    require_matplotlib()
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = figure.add_subplot()
    xs = [p.accuracy for p in curve.points]
    for kind, pick, colour in (("every-turn", lambda p: p.every, PALETTE[0]),
                               ("on-request", lambda p: p.on_request, PALETTE[1])):
        lows = [pick(p)[0] for p in curve.points]
        highs = [pick(p)[1] for p in curve.points]
        ax.fill_between(xs, lows, highs, color=colour, alpha=0.3, gid=f"band:{kind}",
                        linewidth=0)
        ax.plot(xs, lows, marker="o", markersize=3, color=colour, gid=f"curve:{kind}",
                label=f"read {kind.replace('-', ' ')}")
    ax.axhline(curve.none, color="grey", linestyle="--", linewidth=1, gid="none",
               label=f"no sensor (hidden) {curve.none:.2f}")
    ax.axhline(curve.perfect, color="black", linestyle=":", linewidth=1, gid="perfect",
               label=f"sees engagement (oracle) {curve.perfect:.2f}")
    ax.set_xlabel("sensor accuracy (probability the reading is the true level)")
    ax.set_ylabel("expected return of a session")
    ax.set_title(f"{profile.name}: what a sensor of engagement is worth"
                 + (f" ({curve.cost:g} a reading)" if curve.cost else ""), fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    return figure
