"""Shared test helpers: finite differences and small job builders."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# the suite runs strict (graspplan.tolerances): an inaccurate inner solve is an error, in this
# process and in every graspplan subprocess a test starts; set before graspplan is imported
os.environ["GRASPPLAN_STRICT"] = "1"


def pytest_sessionstart(session):
    """In the controlling process, before the xdist workers start (their plugin's hook runs last):
    compile the kernels that numba's cache lacks (a fresh clone: all of them), their two groups in
    parallel processes (:func:`graspplan.quality.compiling.compile_kernels`). Otherwise each xdist
    worker, and each graspplan process a test starts, compiles the same kernels at once: on 2 cores
    a cold cache took the suite from about 3 to 5.5 minutes."""
    config = session.config
    if hasattr(config, "workerinput"):  # an xdist worker: the controller has done it
        return
    from graspplan.quality.compiling import compile_kernels

    seconds = compile_kernels()
    if seconds:
        line = f"graspplan: compiled the kernels ahead (cold cache): {', '.join(f'{g} {s} s' for g, s in seconds.items())}"
        reporter = config.pluginmanager.get_plugin("terminalreporter")
        if reporter is not None:
            reporter.write_line(line)


def central_difference(function, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """Central finite-difference gradient of a scalar function of an array."""
    x = np.asarray(x, dtype=float)
    grad = np.zeros_like(x)
    for index in np.ndindex(x.shape):
        plus, minus = x.copy(), x.copy()
        plus[index] += step
        minus[index] -= step
        grad[index] = (function(plus) - function(minus)) / (2 * step)
    return grad


def normal_difference(function, normals: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """Finite-difference gradient with respect to unit normals, tangential to the unit sphere.

    Each normal is perturbed and re-normalised, so the result is the gradient's component
    tangent to the sphere of unit vectors (the part that is well defined).
    """

    def on_sphere(n):
        return function(n / np.linalg.norm(n, axis=1, keepdims=True))

    return central_difference(on_sphere, normals, step)


def tangential(vectors: np.ndarray, normals: np.ndarray) -> np.ndarray:
    return vectors - np.sum(vectors * normals, axis=1, keepdims=True) * normals


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def random_contacts(rng, k, spread=1.0):
    points = rng.normal(size=(k, 3)) * spread
    normals = rng.normal(size=(k, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return points, normals


def sphere_job(count=3, model="pcwf", quality="simplified_analytic_center", radius=100.0, **search):
    contacts = {"count": count, "model": model}
    if model != "fpc":
        contacts["mu"] = 0.5
    if model == "sfce":
        contacts["torsion_mu"] = 0.1
    job = {"object": {"sphere": {"radius": radius}}, "contacts": contacts, "quality": quality}
    if search:
        job["search"] = search
    return job


@pytest.fixture(autouse=True)
def _written_documents_follow_their_schemas(request):
    """After every test that used ``tmp_path``: each graspplan document left there (result, servo,
    batch summary; found by its ``schema`` key) must follow its JSON Schema (tests/schema_check.py).
    A test that writes documents broken on purpose is marked ``tampered_documents``."""
    yield
    folder = request.node.funcargs.get("tmp_path") if hasattr(request.node, "funcargs") else None
    if folder is None or request.node.get_closest_marker("tampered_documents"):
        return
    from schema_check import check_tree

    check_tree(folder)
