"""``njit``: numba's, after making sure no compiled code of an older source can be loaded.

numba decides whether a function's on-disk cache is stale from the timestamp of that
function's own file only. pwdsim's compiled functions inline one another across modules (the
learners into the kernel, the samplers' helpers into the learners), so an edited helper would
leave its callers' cached machine code in place, and a run would execute the old code. Every
compiled function of pwdsim is therefore declared through this ``njit``: before the first
function of a cache folder is declared in a process, ``drop_stale_cache`` compares that
folder's fingerprint of the compiled sources with the sources on disk and empties the folder
when they differ. Whichever module is imported first (the kernel, a learner, a helper), the
check has run before numba can load anything from that folder, since numba reads its cache
when a function is first called, not when it is declared.

This module imports numba; only the modules that compile import it. It imports numba's
array functions with scipy's BLAS hidden (``_import_numba``): pwdsim's compiled code uses
no BLAS (no ``np.dot``, ``@`` or ``np.linalg``; keep it so), and hiding it saves the import
of ``scipy.linalg``, a fifth of a second of every run's start-up. And it has numba load
each function's cached machine code without first setting up numba's compiler
(``load_without_compiler``): a run that finds its kernels in the cache needs numba's import
and its runtime, not the typing and lowering registries numba otherwise loads before its
first load from the cache (a quarter of a second of every run's start-up, measured in
docs/performance.md).
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from typing import Any, Callable

#: The module whose import ``numba.np.arraymath`` tries at its own import.
_BLAS = "scipy.linalg.cython_blas"


def _import_numba() -> None:
    """Import numba and its array functions without importing ``scipy.linalg``.

    ``numba.np.arraymath``, which numba imports before it compiles or loads any function,
    checks at import whether BLAS is there by importing ``scipy.linalg.cython_blas``, and
    with it all of ``scipy.linalg`` (measured: 0.2 s of the 0.5 s numba takes to be ready,
    on an idle machine). What it decides is only whether ``np.correlate`` and ``np.convolve``
    use BLAS; pwdsim compiles neither. So the module is hidden during that import (an
    ``ImportError``, which numba expects when scipy is absent) and shown again at once:
    ``scipy.linalg`` imports as usual afterwards, and ``np.linalg`` in compiled code, which
    asks for BLAS when it is compiled, still finds it. Nothing is hidden if it is already
    imported."""
    hide = _BLAS not in sys.modules
    if hide:
        sys.modules[_BLAS] = None  # type: ignore[assignment]  # import raises ImportError
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        if hide and sys.modules.get(_BLAS, 0) is None:
            del sys.modules[_BLAS]


_import_numba()

import numba  # noqa: E402

#: The file, in each cache folder, holding the fingerprint of the sources its code was built from.
FINGERPRINT = "pwdsim-sources.sha256"

#: The cache folders already checked in this process.
_checked: set[Path] = set()


def compiled_sources() -> list[Path]:
    """The sources whose code numba compiles into pwdsim's cached functions, or whose
    constants it freezes in: the kernels and their argument tuples, this module, the
    ``pwdsim.sim.learners`` package but for the learners' hyperparameters' models
    (``*args.py``: pydantic, never compiled), ``pwdsim.sim.model.mdp`` and ``pwdsim.vocab``,
    in a stable order."""
    sim = Path(__file__).resolve().parent
    engine = sim / "engine"
    learners = [p for p in sorted((sim / "learners").glob("*.py"))
                if not p.name.endswith("args.py")]
    return [sim / "jit.py", engine / "kernel.py", engine / "q_kernel.py", engine / "pcg64.py",
            engine / "tables.py", *learners, sim / "model" / "mdp.py", sim.parent / "vocab.py"]


def drop_stale_cache(cache_dirs: list[Path], sources: list[Path]) -> bool:
    """Delete every cached ``*.nbi``/``*.nbc`` file in ``cache_dirs`` unless the fingerprint
    stored in each is that of ``sources`` (their bytes, in order), then store it; returns
    whether anything was deleted. Never raises for the file system or a damaged fingerprint:
    a cache that cannot be read or written is left to numba (which then recompiles or does
    not cache)."""
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.read_bytes())
    stamp = digest.hexdigest().encode()
    dropped = False
    for cache_dir in cache_dirs:
        marker = cache_dir / FINGERPRINT
        try:
            if marker.read_bytes() == stamp:
                continue
        except OSError:
            pass
        try:
            for path in [*cache_dir.glob("*.nbi"), *cache_dir.glob("*.nbc")]:
                path.unlink()
                dropped = True
            cache_dir.mkdir(parents=True, exist_ok=True)
            marker.write_bytes(stamp)
        except OSError:
            pass
    return dropped


def cache_dir_of(dispatcher: Any) -> Path | None:
    """The folder where numba caches ``dispatcher``'s machine code, or None if it does not
    cache (numba's cache location is not public API: without it, numba's own timestamp check
    is all there is)."""
    try:
        return Path(dispatcher._cache._cache_path)
    except AttributeError:  # pragma: no cover - a numba that keeps its cache elsewhere
        return None


def _runtime_only(target_context: Any) -> None:
    """What cached machine code needs of numba before it runs: its runtime (NRT: memory
    management of arrays), set up once per process."""
    from numba.core.runtime import rtsys

    rtsys.initialize(target_context)


def load_without_compiler(dispatcher: Any) -> None:
    """Have numba load ``dispatcher``'s cached machine code without setting up its compiler.

    Before numba loads a function from its cache, it "refreshes" its target context: it
    imports and installs every typing and lowering registry it has (arrays, dictionaries,
    random numbers, linear algebra with ``scipy.linalg``, ...), which only compiling needs;
    loading needs numba's runtime (``_runtime_only``) and the code's own library. So while
    this dispatcher's cache loads, the context's ``refresh`` is that alone (an attribute on
    the context, set and removed within numba's load, which holds numba's compiler lock). On
    a cache miss numba compiles as usual, and its compiler refreshes the context itself, in
    full; if the lean load fails for any reason, the cache is loaded numba's own way.
    numba's cache object is not public API: where it is not there, nothing changes."""
    cache = getattr(dispatcher, "_cache", None)
    load = getattr(cache, "load_overload", None)
    if load is None:  # pragma: no cover - a numba that keeps its cache elsewhere
        return

    def load_overload(signature: Any, target_context: Any) -> Any:
        target_context.refresh = lambda: _runtime_only(target_context)
        try:
            return load(signature, target_context)
        except Exception:  # whatever it was, numba's own way (below) is tried instead
            pass
        finally:
            del target_context.refresh
        return load(signature, target_context)

    cache.load_overload = load_overload


def njit(*args: Any, **kwargs: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(*args, **kwargs)`` as a decorator factory (``@njit(cache=True, ...)``),
    checking the new function's cache folder once per process (``drop_stale_cache``), and
    loading its cached code without numba's compiler (``load_without_compiler``)."""
    decorate = numba.njit(*args, **kwargs)

    def declare(function: Callable[..., Any]) -> Any:
        dispatcher = decorate(function)
        folder = cache_dir_of(dispatcher)
        if folder is not None and folder not in _checked:
            drop_stale_cache([folder], compiled_sources())
            _checked.add(folder)
        load_without_compiler(dispatcher)
        return dispatcher

    return declare
