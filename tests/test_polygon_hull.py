"""The enumerated facets of three inscribed polygons (quality/epsilon/polygon_hull.py) against Qhull:
every Qhull facet found, the same inradius, None where the enumeration cannot vouch for the
facets (then Qhull decides), and the L1 bracket the same either way."""

from __future__ import annotations

import numpy as np
import pytest
from epsilon_helpers import closed_grasp

from graspplan.contacts import ContactSet
from graspplan.quality.epsilon import bracket as bracket_module
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon.bracket import _tangential_forces, inradius, inscribed_polytope, pyramid_wrenches
from graspplan.quality.epsilon.support_function import SupportFunction


def _qhull(contacts, edges, focus=None, levels=12):
    return inradius(pyramid_wrenches(contacts, edges, focus=focus, levels=levels))


@pytest.mark.parametrize("seed", [0, 2, 5])
@pytest.mark.parametrize("edges, focused", [(5, False), (8, False), (5, True)])
def test_every_qhull_facet_is_enumerated_and_the_inradius_agrees(seed, edges, focused):
    contacts = closed_grasp("pcwf", 3, seed)
    focus = _tangential_forces(SupportFunction(contacts, "l1"), wd.worst_direction(SupportFunction(contacts, "l1")).force) if focused else None
    points, radius, facets = inscribed_polytope(contacts, edges, focus=focus, levels=3)
    assert type(facets).__name__ == "Facets"  # enumerated, not Qhull's
    reference, hull = _qhull(contacts, edges, focus, 3)
    assert radius == pytest.approx(reference, rel=1e-12) and radius > 0
    # the same point set (the enumeration drops duplicated angles only)
    assert len(points) <= len(hull.points)
    assert np.abs(np.sort(points, axis=0) - np.sort(np.unique(hull.points, axis=0), axis=0)).max() < 1e-14
    # each of Qhull's facet hyperplanes is one of the enumerated ones, and every enumerated one
    # supports the points (all on its inner side)
    gaps = np.min(np.linalg.norm(hull.equations[:, None, :] - facets.equations[None, :, :], axis=2), axis=1)
    assert gaps.max() < 1e-9
    assert np.max(points @ facets.equations[:, :6].T + facets.equations[:, 6]) < 1e-12


def test_without_force_closure_qhull_decides():
    """Three contacts on one side of the sphere: the origin is outside the polytope; the
    enumeration declines and the radius is Qhull's 0."""
    angles = np.array([0.0, 0.4, 0.8])
    points = np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)
    contacts = ContactSet.uniform(points, points, "pcwf", mu=0.5)
    from graspplan.quality.epsilon.polygon_hull import polygon_facets

    G = contacts.grasp
    nu = -contacts.normals
    bases = bracket_module.tangent_bases(nu)
    uniform = 2 * np.pi * np.arange(8) / 8
    centres = np.array([G[:, 3 * i : 3 * i + 3] @ nu[i] for i in range(3)])
    axes = np.array([(0.5 * bases[i].T) @ G[:, 3 * i : 3 * i + 3].T for i in range(3)])
    assert polygon_facets(centres, axes, [uniform] * 3)[1] is None
    assert inscribed_polytope(contacts, 8)[1] == 0.0 == _qhull(contacts, 8)[0]


def test_a_symmetric_grasp_gets_qhulls_radius():
    """Three contacts 120 degrees apart on a sphere's equator (many facets through more than six
    points): enumerated or not, the radius is Qhull's."""
    angles = 2 * np.pi * np.arange(3) / 3
    points = np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)
    contacts = ContactSet.uniform(points, points, "pcwf", mu=0.7)
    for edges in (6, 8):
        assert inscribed_polytope(contacts, edges)[1] == pytest.approx(_qhull(contacts, edges)[0], rel=1e-12)


def test_the_l1_bracket_is_the_same_with_qhull(monkeypatch):
    contacts = closed_grasp("pcwf", 3, 2)
    support = SupportFunction(contacts, "l1")
    worst = wd.worst_direction(support)
    enumerated = bracket_module.bracket(support, worst)
    monkeypatch.setattr(bracket_module, "polygon_facets", lambda centres, axes, angles: (None, None))
    qhull = bracket_module.bracket(SupportFunction(contacts, "l1"), worst)
    assert enumerated.lower == pytest.approx(qhull.lower, rel=1e-12)
    assert enumerated.upper == qhull.upper and enumerated.rounds == qhull.rounds
