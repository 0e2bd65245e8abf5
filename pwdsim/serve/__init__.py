"""``pwdsim serve``: a local web page where a clinician edits a profile, sees every problem as
they type, and sees what the robot would do. A face on the library: the checker, the optimum
and the training are ``pwdsim.profiles``'s and ``pwdsim.sim``'s (docs/serve.md).

``app`` (routes and the token, Host and size checks), ``api`` (requests answered by the
library), ``save`` (comment-keeping edits and conflict-checked saves), ``server`` (binding
127.0.0.1 and running uvicorn), ``static/`` (the page: HTML, CSS and plain JavaScript, no build
step, nothing fetched from the network). Starlette, uvicorn and ruamel.yaml are the ``serve``
extra; importing this package needs none of them (``require`` says which is missing).
"""

from __future__ import annotations


def require() -> None:
    """``DependencyError`` naming the ``serve`` extra when Starlette, uvicorn or ruamel.yaml is
    missing."""
    import importlib.util

    from pwdsim.errors import DependencyError, install_command

    missing = [name for module, name in (("starlette", "Starlette"), ("uvicorn", "uvicorn"),
                                         ("ruamel.yaml", "ruamel.yaml"))
               if _find_spec(importlib.util, module) is None]
    if missing:
        raise DependencyError(f"pwdsim serve needs {' and '.join(missing)}, which "
                              f"{'is' if len(missing) == 1 else 'are'} not installed; install "
                              f"them with: {install_command('serve')}")


def _find_spec(util, module: str):
    try:
        return util.find_spec(module)
    except ModuleNotFoundError:  # ruamel itself missing, for ruamel.yaml
        return None
