"""``pwdsim serve``: the local page for clinicians."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    _fail,
    _reports_errors,
    app,
)
from pwdsim.serve.server import (
    DEFAULT_PORT as _SERVE_PORT,  # the standard library's alone
)


@app.command(short_help="Edit profiles in a local web page, checked as you type.")
@_reports_errors
def serve(
    target: Annotated[Optional[str], typer.Argument(
        metavar="PROFILE|FOLDER", help="A profile file to open (its folder is served), or a "
        "folder of profiles. Default: this folder.", show_default=False)] = None,
    port: Annotated[Optional[int], typer.Option(
        "--port", metavar="N", help=f"The port on 127.0.0.1 to listen on. Default: {_SERVE_PORT}.",
        show_default=False)] = None,
    no_browser: Annotated[bool, typer.Option(
        "--no-browser", help="Print the address only; do not open a browser.")] = False,
) -> None:
    """Open a local web page to edit profiles, see every problem as you type, and see what the
    robot would do; only this computer can reach it (docs/serve.md). Ctrl-C stops it."""
    from pwdsim.serve import require

    require()
    from pwdsim.serve.server import serve as serve_page

    def ready(url: str) -> None:
        _fail(f"pwdsim serve: open {url}\n(only this computer can reach it; Ctrl-C stops it)")
        if not no_browser:
            import webbrowser

            webbrowser.open(url)

    try:
        serve_page(target, _SERVE_PORT if port is None else port, on_ready=ready)
    except KeyboardInterrupt:
        _fail("stopped; run pwdsim serve again to go on (saved profiles are on disk)")
        raise typer.Exit(130) from None
