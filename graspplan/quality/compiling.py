"""Which jobs run the compiled kernels, and whether those are compiled yet.

The worst-direction search of the epsilons has two implementations that the tests hold together:
the numba kernels (L1 and LINF: :mod:`graspplan.quality.epsilon.kernels`, with the conic solver of
:mod:`graspplan.solvers.conic_kernels`; L2 with FPC and PCWF contacts:
:mod:`graspplan.quality.epsilon.l2_kernels`) and the numpy and Clarabel reference path. The kernels
are 2-3 times (L2: 10 times) faster per search but take about 50 s of CPU to compile, once (the
command line compiles them ahead, in two groups in parallel processes: about 30 s on 2 cores; see
:func:`compile_kernels`): numba caches them on disk (beside the package, in ``__pycache__``;
where that folder is not writable, in the per-user cache directory, ``$XDG_CACHE_HOME/numba`` or
``~/.cache/numba``; or in ``$NUMBA_CACHE_DIR`` when that is set). The compile ahead also builds
the worst-direction kernels into extension modules that later processes load without numba
(:mod:`graspplan.native`; the same results to the bit).

A job runs the kernels when its quality function is one that has them (the epsilons, g1 and
g2: their flows evaluate the worst direction hundreds of times); every other job (the simplified
functions, g3, fc_margin, the classical ones) reports its few chosen grasps' epsilons on the
reference path and compiles nothing. The choice depends on the job alone, never on the state of
the cache, so a job gives the same numbers on its first run and on every later one.
"""

from __future__ import annotations

from . import base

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


def kernels_cached(module=None, names=()) -> bool:
    """Whether the kernels ``names`` of ``module`` (default: the worst-direction kernels) load
    from numba's cache rather than compile. Cheap: it reads the cache indexes, compiles nothing.
    The default also needs the groups' modules built ahead (:mod:`graspplan.native`), where
    those are on and their build has not failed; where they are all built, that is the answer."""
    if module is None:
        from .. import native

        states = [native.state(group) for group in native.ENTRY_POINTS]
        if "missing" in states:
            return False  # the compile ahead builds them (from numba's cache, where that is warm)
        if all(state == "built" for state in states):
            return True  # and numba is not imported to say so
        from ..solvers import conic_kernels

        # the worst-direction kernels (those the modules hold: the L1 / LINF search, the L2 one,
        # the three-contact facet enumeration, the sphere cover), and the conic solver they call,
        # cached in its own module's folder
        dispatchers = [conic_kernels.conic_solve, *(native.dispatcher(name) for entries in native.ENTRY_POINTS.values() for _, name in entries)]
        return all(_dispatcher_cached(compiled) for compiled in dispatchers)
    return all(_dispatcher_cached(getattr(module, name)) for name in names)


def cache_directory(module=None, name: str = "refine") -> str | None:
    """Where numba keeps (or will keep) the kernels of ``module`` (None when caching is off)."""
    if module is None:
        from .epsilon import kernels as module
    cache = getattr(getattr(module, name), "_cache", None)
    return getattr(cache, "_cache_path", None)


#: what the command line says once before a cold compile (it takes more than a few seconds)
COMPILING = "compiling kernels, one time (about {seconds} s on 2 cores; cached in {where})"


# -- compiling ahead, in parallel ----------------------------------------------------------------
#: the compiled kernels in two groups of about equal compile time (27-32 s each, side by side on
#: a 2-core machine, with the numba of constraints.txt), each compiled by :func:`compile_group` in
#: its own process, so that a cold cache fills in the time of the longer group instead of the sum
#: of all (about 50 s in one process); per group, the (module, dispatcher names) whose cache
#: entries say that it is compiled
GROUPS = {
    # the L1 / LINF tangent-plane refinement (with the conic solver it calls), the servo loop, the
    # sphere cover of the L1 bracket of four or more contacts. Cold, in parallel on 2 cores (18
    # December 2026): this group 40 s, the other 33 s; alone, in one process, the refinement takes
    # 24 s, the servo loop 5, the cover 7, and the other group's polish 6, L2 kernels 10, facet
    # enumeration 9 (no split of these evens the two groups by more than about 4 s)
    "refine": (
        ("graspplan.quality.epsilon.kernels", ("refine",)),
        ("graspplan.servo.compiled", ("servo_loop",)),
        ("graspplan.quality.epsilon.cover_kernels", ("certify",)),
    ),
    # the L1 Newton polish and batch values, the L2 search and polish, the facet enumeration
    "others": (
        ("graspplan.quality.epsilon.kernels", ("polish", "support_values")),
        ("graspplan.quality.epsilon.l2_kernels", ("l2_values", "l2_search", "l2_refine")),
        ("graspplan.quality.epsilon.polygon_kernels", ("enumerate_facets",)),
    ),
}


def group_cached(group: str) -> bool:
    """Whether every kernel of ``group`` (a key of :data:`GROUPS`) loads without compiling: from
    the group's module built ahead (:mod:`graspplan.native`) and, for the kernels it does not hold
    (the servo loop), from numba's cache; from numba's cache alone where the modules are off or
    their build failed. A module not built yet makes the group cold: the compile ahead builds it."""
    import importlib

    from .. import native

    state = native.state(group) if group in native.ENTRY_POINTS else "off"
    if state == "missing":
        return False
    built = {name for _, name in native.ENTRY_POINTS.get(group, ())} if state == "built" else set()
    return all(
        _dispatcher_cached(getattr(importlib.import_module(module), name))
        for module, names in GROUPS[group]
        for name in names
        if name not in built
    )


def _warm_up_grasp(model: str = "pcwf", count: int = 3):
    """Three contacts 120 degrees apart on the unit sphere's equator, mu 0.5: force closure (four:
    a regular tetrahedron's vertices)."""
    import numpy as np

    from ..contacts import ContactSet

    if count == 4:
        points = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]]) / np.sqrt(3.0)
        return ContactSet.uniform(points, points, model, 0.5)
    angles = np.array([0.0, 2.0 * np.pi / 3.0, -2.0 * np.pi / 3.0])
    points = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(3)])
    return ContactSet.uniform(points, points, model, 0.5)


def _warm_up_cover(support) -> None:
    """The sphere cover's kernel through the call its bracket makes (``sphere_cover.certify``), at
    a level half the support value of one direction: proved at once, without the searches whose
    kernels the other group compiles."""
    import numpy as np

    from .epsilon import sphere_cover
    from .epsilon.inscribed import pyramid_wrenches

    value = support.values(np.eye(6)[:1])[0]
    sphere_cover.certify(support, pyramid_wrenches(support.contacts, 5), 0.5 * float(value))


def compile_group(group: str) -> None:
    """Compile (or load from the cache) the kernels of ``group`` in this process, by small real
    computations through the functions the jobs call, so that each kernel compiles for the
    argument types the jobs pass (what the computations return is dropped); then build the
    group's module ahead of time from them (:func:`graspplan.native.build`), where it is not
    built. The computations run on numba's dispatchers, never on a module built before."""
    from .. import native

    if group not in GROUPS:
        raise ValueError(f"no kernel group {group!r}; the groups are {', '.join(GROUPS)}")
    with native.numba_only():
        _warm_up(group)
    if native.state(group) == "missing":
        native.build(group)  # from the kernels just compiled or loaded; a failure leaves its marker


def _warm_up(group: str) -> None:
    """:func:`compile_group`'s computations."""
    import numpy as np

    from .epsilon import worst_direction as search
    from .epsilon.support_function import Budget, SupportFunction

    grasp = _warm_up_grasp()
    l1 = SupportFunction(grasp, Budget.L1)
    direction = search.seed_directions(l1)[0]
    if group == "refine":
        search.refine(l1, direction, polish=False)
        from ..servo.run import run_servo
        from ..spec.job import parse_job

        finger = {"finger": [0.0, 0.0], "angle": 0.0}
        job = {
            "name": "compile-servo", "object": {"sphere": {"radius": 1.0}}, "quality": "simplified_analytic_center",
            "contacts": {"count": 2, "model": "sfce", "mu": 0.5, "torsion_mu": 0.1},
            "servo": {"fingertip_radius": 0.2, "fingers": [dict(finger, object=[0.0, 1.6]), dict(finger, object=[0.0, -1.6])],
                      "motion": {"twist": [0.0, 0.0, 0.1, 0.0, 0.0, 0.0], "duration": 0.01}, "gain": 0.5, "time_step": 0.001, "record_every": 1},
        }  # fmt: skip
        run_servo(parse_job(job))
        _warm_up_cover(SupportFunction(_warm_up_grasp(count=4), Budget.L1))
    elif group == "others":
        search._values(l1, np.ascontiguousarray(search.seed_directions(l1)[:4]))
        value, force = l1.support(direction)
        search._newton_polish(l1, value, direction, force, 0)
        search.worst_direction(SupportFunction(grasp, Budget.L2))
        from .epsilon.inscribed import inscribed_polytope

        inscribed_polytope(grasp, 8, compiled=True)


def compile_kernels(processes: int | None = None) -> dict:
    """Compile every kernel group that numba's cache lacks, the groups in parallel processes (at
    most ``processes``, default: the usable cores): a cold cache then fills in about the time of
    one group. Returns ``{group: seconds}`` of the groups compiled, each until its own process
    ended (an empty dict when every one is cached).

    Raises
    ------
    RuntimeError
        A group's process failed (its last line of error output is in the message).
    """
    import subprocess
    import sys
    import time
    from concurrent.futures import ThreadPoolExecutor

    from ..multistart import default_workers

    cold = [group for group in GROUPS if not group_cached(group)]
    if processes is None:
        processes = default_workers()
    seconds = {}
    for first in range(0, len(cold), max(1, processes)):
        began = time.perf_counter()
        running = {
            group: subprocess.Popen(
                [sys.executable, "-c", f"from graspplan.quality.compiling import compile_group; compile_group({group!r})"],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
            for group in cold[first : first + max(1, processes)]
        }
        failed = []

        def finish(item):  # each group's own time: its process waited for on its own thread
            group, process = item
            _, errors = process.communicate()
            return group, process.returncode, errors, round(time.perf_counter() - began, 1)

        with ThreadPoolExecutor(len(running)) as waiting:  # every process is waited for, failed or not
            for group, code, errors, elapsed in waiting.map(finish, running.items()):
                if code != 0:
                    failed.append((group, (errors.strip().splitlines() or ["(no error output)"])[-1]))
                else:
                    seconds[group] = elapsed
        if failed:
            raise RuntimeError("; ".join(f"compiling the kernel group {group!r} failed: {last}" for group, last in failed))
    return seconds
