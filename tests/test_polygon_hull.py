"""The enumerated facets of three inscribed polygons (quality/epsilon/polygon_hull.py) against Qhull:
every Qhull facet found, the same inradius (0 outside force closure), Qhull where the enumeration
cannot vouch for the facets, and the L1 bracket the same either way."""

from __future__ import annotations

import numpy as np
import pytest
from epsilon_helpers import closed_grasp

from graspplan.contacts import ContactSet
from graspplan.quality.epsilon import bracket as bracket_module
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon import inscribed as inscribed_module
from graspplan.quality.epsilon.bracket import _tangential_forces
from graspplan.quality.epsilon.inscribed import inradius, inscribed_polytope, pyramid_wrenches
from graspplan.quality.epsilon.support_function import SupportFunction


def _qhull(contacts, edges, focus=None, levels=12):
    return inradius(pyramid_wrenches(contacts, edges, focus=focus, levels=levels))


@pytest.mark.parametrize("compiled", [False, True], ids=["numpy", "compiled"])
@pytest.mark.parametrize("seed", [0, 2, 5])
@pytest.mark.parametrize("edges, focused", [(5, False), (8, False), (5, True)])
def test_every_qhull_facet_is_enumerated_and_the_inradius_agrees(seed, edges, focused, compiled):
    contacts = closed_grasp("pcwf", 3, seed)
    focus = _tangential_forces(SupportFunction(contacts, "l1"), wd.worst_direction(SupportFunction(contacts, "l1")).force) if focused else None
    points, radius, facets = inscribed_polytope(contacts, edges, focus=focus, levels=3, compiled=compiled)
    assert type(facets).__name__ == "Facets"  # enumerated, not Qhull's
    reference, hull = _qhull(contacts, edges, focus, 3)
    assert radius == pytest.approx(reference, rel=1e-12) and radius > 0
    # the same point set (the enumeration drops duplicated angles only)
    assert len(points) <= len(hull.points)
    assert np.abs(np.sort(points, axis=0) - np.sort(np.unique(hull.points, axis=0), axis=0)).max() < 1e-14
    _assert_same_facets(points, facets, hull)


def _gaps(mine: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Each row of ``mine``'s distance to the nearest row of ``theirs`` (a k-d tree: large
    polytopes have tens of thousands of facets)."""
    from scipy.spatial import cKDTree

    return cKDTree(theirs).query(mine)[0]


def _assert_same_facets(points, facets, hull):
    """Each of Qhull's facet hyperplanes is one of the enumerated ones, and every enumerated one
    has all points on its inner side."""
    assert _gaps(hull.equations, facets.equations).max() < 1e-9
    assert np.max(points @ facets.equations[:, :6].T + facets.equations[:, 6]) < 1e-12


@pytest.mark.parametrize("compiled", [False, True], ids=["numpy", "compiled"])
@pytest.mark.parametrize("spread", [0.8, 2.2])
@pytest.mark.parametrize("edges", [8, 32])
def test_outside_force_closure_the_radius_is_zero_and_the_facets_are_qhulls(spread, edges, compiled):
    """Three contacts on one side of a sphere's equator (0.8 rad: the origin outside the polytope;
    2.2 rad: on its boundary, a facet holding two whole polygons through the origin): radius 0, as
    Qhull's, and the same facets (the bracket's search starts from them); 32 edges a polygon (96
    vertices) for the compiled kernel's climb to the extremes (``CLIMB_FROM``)."""
    angles = np.array([0.0, spread / 2, spread])
    points = np.stack([np.cos(angles), np.sin(angles), 0.1 * np.arange(3)], axis=1)
    normals = points / np.linalg.norm(points, axis=1)[:, None]
    contacts = ContactSet.uniform(points, normals, "pcwf", mu=0.5)
    points, radius, facets = inscribed_polytope(contacts, edges, compiled=compiled)
    assert type(facets).__name__ == "Facets"
    reference, hull = _qhull(contacts, edges)
    assert radius == 0.0 == reference
    _assert_same_facets(points, facets, hull)


@pytest.mark.parametrize("compiled", [False, True], ids=["numpy", "compiled"])
def test_a_facet_through_the_origin_is_found(compiled):
    """Random three-contact grasps on the ellipsoid (1, 1, 3), mu 0.5, often have one contact's
    polygon on one side of the hyperplane holding the other two (their wrenches span only five
    dimensions): the origin is on the polytope's boundary. Radius 0 and Qhull's facets."""
    from graspplan.surfaces import Ellipsoid

    rng = np.random.default_rng(15)
    surface = Ellipsoid([1.0, 1.0, 3.0])
    checked = 0
    for _ in range(20):
        sample = surface.random(rng, 3)
        contacts = ContactSet.uniform(sample.points, sample.normals, "pcwf", mu=0.5)
        points, radius, facets = inscribed_polytope(contacts, 8, compiled=compiled)
        if type(facets).__name__ != "Facets" or not np.any(facets.equations[:, 6] == 0.0):
            continue
        reference, hull = _qhull(contacts, 8)
        assert radius == 0.0 == reference
        _assert_same_facets(points, facets, hull)
        checked += 1
    assert checked >= 3


def test_a_symmetric_grasp_gets_qhulls_radius():
    """Three contacts 120 degrees apart on a sphere's equator (many facets through more than six
    points): enumerated or not, the radius is Qhull's."""
    angles = 2 * np.pi * np.arange(3) / 3
    points = np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)
    contacts = ContactSet.uniform(points, points, "pcwf", mu=0.7)
    for edges in (6, 8):
        for compiled in (False, True):
            assert inscribed_polytope(contacts, edges, compiled=compiled)[1] == pytest.approx(_qhull(contacts, edges)[0], rel=1e-12)


def test_the_l1_bracket_is_the_same_with_qhull(monkeypatch):
    contacts = closed_grasp("pcwf", 3, 2)
    support = SupportFunction(contacts, "l1")
    worst = wd.worst_direction(support)
    enumerated = bracket_module.bracket(support, worst)
    monkeypatch.setattr(inscribed_module, "polygon_facets", lambda centres, axes, angles, compiled=False: (None, None))
    qhull = bracket_module.bracket(SupportFunction(contacts, "l1"), worst)
    assert enumerated.lower == pytest.approx(qhull.lower, rel=1e-12)
    assert enumerated.upper == qhull.upper and enumerated.rounds == qhull.rounds


@pytest.mark.parametrize(
    "seed, trials, edges, lowest_mu, qhull_trials, least",
    [(3, 40, (4, 10), 0.2, 0, 30), (8, 6, (32, 36), 0.3, 2, 4)],
    ids=["scanned", "climbed"],
)
def test_the_compiled_enumeration_agrees_with_numpys_on_random_polygons(seed, trials, edges, lowest_mu, qhull_trials, least):
    """Random three-contact sets (not all force closure), frictions, edge counts and extra angles:
    the compiled kernel's facets are the numpy enumeration's (each hyperplane of one among the
    other's; numpy finds each polygon's extremes from its sinusoid's phase), the same inradius; it
    falls back to Qhull only where numpy's does or its stricter independence test refuses, never the
    other way round. ``scanned``: 4-9 edges, every vertex tested; ``climbed``: 32-35 edges (96 or
    more vertices: ``CLIMB_FROM``, where the kernel climbs to each polygon's extremes), the first two
    also against Qhull's facets and inradius."""
    from graspplan.quality.epsilon import polygon_kernels
    from graspplan.surfaces import Ellipsoid

    rng = np.random.default_rng(seed)
    surface = Ellipsoid([1.0, 1.5, 2.0])
    compared = 0
    for trial in range(trials):
        sample = surface.random(rng, 3)
        contacts = ContactSet.uniform(sample.points, sample.normals, "pcwf", mu=float(rng.uniform(lowest_mu, 1.0)))
        extra = [rng.uniform(0, 2 * np.pi, size=int(rng.integers(0, 4 if trials > 10 else 6))) for _ in range(3)]
        count = int(rng.integers(*edges))
        numpy_points, numpy_radius, numpy_facets = inscribed_polytope(contacts, count, extra=extra)
        points, radius, facets = inscribed_polytope(contacts, count, extra=extra, compiled=True)
        assert (len(points) >= polygon_kernels.CLIMB_FROM) == (edges[0] * 3 >= polygon_kernels.CLIMB_FROM)
        if type(facets).__name__ != "Facets":
            continue  # Qhull's, as the caller does
        assert type(numpy_facets).__name__ == "Facets"
        assert radius == pytest.approx(numpy_radius, rel=1e-12, abs=1e-15)
        for mine, theirs in ((facets.equations, numpy_facets.equations), (numpy_facets.equations, facets.equations)):
            assert _gaps(mine, theirs).max() < 1e-9
        if trial < qhull_trials:  # Qhull on these points (a few: 100 points take it about a second)
            reference, hull = inradius(points)
            assert radius == pytest.approx(reference, rel=1e-12, abs=1e-15)
            _assert_same_facets(points, facets, hull)
        compared += 1
    assert compared >= least


def test_the_kernels_null_space_solves_and_refuses_dependent_points():
    from graspplan.quality.epsilon import polygon_kernels

    rng = np.random.default_rng(0)
    for rank in (4, 5):
        rows = rng.normal(size=(rank, 6))
        n0, null = np.empty(6), np.empty((6, 6 - rank))
        assert polygon_kernels._qr_null(rows, 1e-8, n0, null)
        assert np.allclose(rows @ n0, 1.0, atol=1e-12)
        assert np.allclose(null.T @ null, np.eye(6 - rank), atol=1e-12) and np.abs(rows @ null).max() < 1e-12
        assert np.abs(null.T @ n0).max() < 1e-12  # minimum norm: no part along the null space
        dependent = rows.copy()
        dependent[-1] = dependent[0] + 1e-10 * rng.normal(size=6)  # two points 1e-10 apart
        assert not polygon_kernels._qr_null(dependent, 1e-8, n0, null)
