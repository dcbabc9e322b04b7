"""Which jobs run the compiled kernels, and whether those are compiled yet.

The worst-direction search of the epsilons has two implementations that the tests hold together:
the numba kernels (L1 and LINF: :mod:`graspplan.quality.epsilon.kernels`, with the conic solver of
:mod:`graspplan.solvers.conic_kernels`; L2 with FPC and PCWF contacts:
:mod:`graspplan.quality.epsilon.l2_kernels`) and the numpy and Clarabel reference path. The kernels
are 2-3 times (L2: 10 times) faster per search but take about 45 s to compile on a 2-core machine, once:
numba caches them on disk (beside the package, in ``__pycache__``; where that folder is not
writable, in the per-user cache directory, ``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``; or
in ``$NUMBA_CACHE_DIR`` when that is set).

A job runs the kernels when its quality function is one that has them (the epsilons, g1 and
g2: their flows evaluate the worst direction hundreds of times); every other job (the simplified
functions, g3, fc_margin, the classical ones) reports its few chosen grasps' epsilons on the
reference path and compiles nothing. The choice depends on the job alone, never on the state of
the cache, so a job gives the same numbers on its first run and on every later one.
"""

from __future__ import annotations

from . import base

#: the kernels a search with the compiled path calls first (their callees come with them)
ENTRY_POINTS = ("refine", "polish", "support_values")


def uses_kernels(quality_name: str) -> bool:
    """Whether a job whose search optimises ``quality_name`` runs the compiled kernels."""
    base._load()
    cls = base._REGISTRY.get(quality_name)
    return bool(cls is not None and cls.kernels)


def _dispatcher_cached(dispatcher) -> bool:
    """True when numba's on-disk cache holds at least one compiled version of ``dispatcher``
    for the current source (its index is keyed on the source file's time stamp and size)."""
    if dispatcher.overloads:
        return True
    cache = getattr(dispatcher, "_cache", None)
    cache_file = getattr(cache, "_cache_file", None)
    if cache_file is None:
        return False
    try:
        return bool(cache_file._load_index())
    except Exception:  # an unreadable index is recompiled by numba: count it as cold
        return False


def kernels_cached(module=None, names=ENTRY_POINTS) -> bool:
    """Whether the kernels ``names`` of ``module`` (default: the worst-direction kernels) load
    from numba's cache rather than compile. Cheap: it reads the cache indexes, compiles nothing."""
    if module is None:
        from ..solvers import conic_kernels
        from .epsilon import kernels as module

        from .epsilon import l2_kernels, polygon_kernels

        # the worst-direction kernels call the conic solver, cached in its own module's folder;
        # the L1 bracket of three point contacts enumerates its facets on its own kernel, and the
        # L2 searches (g1, epsilon_l2) run on theirs
        others = (conic_kernels.conic_solve, polygon_kernels.enumerate_facets, l2_kernels.l2_values, l2_kernels.l2_search, l2_kernels.l2_refine)
        if not all(_dispatcher_cached(dispatcher) for dispatcher in others):
            return False
    return all(_dispatcher_cached(getattr(module, name)) for name in names)


def cache_directory(module=None, name: str = "refine") -> str | None:
    """Where numba keeps (or will keep) the kernels of ``module`` (None when caching is off)."""
    if module is None:
        from .epsilon import kernels as module
    cache = getattr(getattr(module, name), "_cache", None)
    return getattr(cache, "_cache_path", None)


#: what the command line says once before a cold compile (it takes more than a few seconds)
COMPILING = "compiling kernels, one time (about {seconds} s on 2 cores; cached in {where})"
