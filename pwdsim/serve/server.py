"""Running the page: what ``pwdsim serve`` serves, the socket on 127.0.0.1, and uvicorn.

The socket is bound here, before uvicorn starts, so that a busy port is a clear error and the
address printed is the one listened on; uvicorn serves on it until Ctrl-C, which it answers
by finishing the requests under way, and then re-raises (``KeyboardInterrupt``: the command
line's exit status 130).
"""

from __future__ import annotations

import errno
import secrets
import socket
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pwdsim.errors import PwdsimError

#: The port ``pwdsim serve`` listens on unless told (Jupyter's 8888 is often taken by Jupyter).
DEFAULT_PORT = 8765
#: The only address listened on.
LOOPBACK = "127.0.0.1"


@dataclass(frozen=True)
class Target:
    """What to serve: ``folder``, and the profile file in it to open first (or ``None``)."""

    folder: Path
    initial: str | None


def target_of(spec: str | Path | None) -> Target:
    """``pwdsim serve``'s argument: a folder of profiles (default: the current one) or one
    profile file (its folder is served, the file opened first). ``PwdsimError`` when it is
    neither."""
    path = Path(spec) if spec is not None else Path.cwd()
    if path.is_dir():
        return Target(path.resolve(), None)
    if path.is_file():
        if path.suffix not in (".yaml", ".yml"):
            raise PwdsimError(f"{path}: not a profile file; give a .yaml file or a folder of them")
        return Target(path.resolve().parent, path.name)
    raise PwdsimError(f"{path}: no such file or folder; give a profile file or a folder of "
                      "profiles (default: this folder)")


def bind(port: int) -> socket.socket:
    """A listening socket on 127.0.0.1:``port``; ``PwdsimError`` for a port out of range
    (0 included: the address printed must be known before the browser opens) or in use."""
    if not 1 <= port <= 65535:
        raise PwdsimError(f"--port {port}: give a port from 1 to 65535 (default {DEFAULT_PORT})")
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.bind((LOOPBACK, port))
        sock.listen(128)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise PwdsimError(f"port {port} is in use (another pwdsim serve, or another "
                              "program); choose another with --port N") from None
        if exc.errno == errno.EACCES:
            raise PwdsimError(f"port {port} needs privileges here; choose one above 1023 with "
                              "--port N") from None
        raise PwdsimError(f"cannot listen on {LOOPBACK}:{port}: {exc.strerror or exc}") from None
    return sock


def address(sock: socket.socket, token: str) -> str:
    """The page's address, token included: what to open in a browser."""
    return f"http://{LOOPBACK}:{sock.getsockname()[1]}/?token={token}"


def new_token() -> str:
    """A random token, as Jupyter's: 192 bits, URL-safe."""
    return secrets.token_urlsafe(24)


def server_for(app: Any) -> Any:
    """A ``uvicorn.Server`` for ``app``, quiet but for errors (the page shows the rest)."""
    import uvicorn

    return uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False,
                                         lifespan="off"))


def serve(spec: str | Path | None, port: int = DEFAULT_PORT, *,
          on_ready: Callable[[str], None] = lambda url: None) -> None:
    """Serve the page for ``spec`` (see ``target_of``) on 127.0.0.1:``port`` until Ctrl-C.

    ``on_ready(url)`` is called once the port listens, with the tokenised address (the command
    line prints it and opens the browser on it). Raises ``DependencyError`` when the ``serve``
    extra is missing, ``PwdsimError`` for a bad target or port, and ``KeyboardInterrupt``
    after a clean stop on Ctrl-C.
    """
    from pwdsim.serve import require

    require()
    from pwdsim.serve.app import create_app

    target = target_of(spec)
    token = new_token()
    sock = bind(port)
    try:
        app = create_app(target.folder, token, initial=target.initial)
        on_ready(address(sock, token))
        server_for(app).run(sockets=[sock])
    finally:
        sock.close()
