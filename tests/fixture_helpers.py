"""Builders shared by the fixture tests: an exact 3-2-1 block layout and small fixture jobs."""

from __future__ import annotations

import numpy as np

from graspplan.contacts import ContactSet

#: half-extents of the test block (mm): the superquadric radii
A, B, C = 50.0, 30.0, 20.0


def block_321(bottom, side, end, clamps=(), torque_scale=50.0) -> ContactSet:
    """Frictionless contacts on an exact box ``[-A, A] x [-B, B] x [-C, C]``.

    bottom: three (x, y) on z = -C; side: two (x, z) on y = -B; end: one (y, z) on x = -A;
    clamps: (point, outward normal) pairs.
    """
    points = [(x, y, -C) for x, y in bottom] + [(x, -B, z) for x, z in side] + [(-A, y, z) for y, z in end]
    normals = [(0, 0, -1)] * 3 + [(0, -1, 0)] * 2 + [(-1, 0, 0)]
    for point, normal in clamps:
        points.append(point)
        normals.append(normal)
    points = np.array(points, dtype=float)
    return ContactSet.uniform(points, np.array(normals, dtype=float), "fpc", torque_scale=torque_scale)


def closed_form_determinant(bottom, side, torque_scale) -> float:
    """``det G_L = 2 A_s (x5 - x4) / L^3`` (docs/fixtures.md), A_s the bottom triangle's signed area."""
    (x1, y1), (x2, y2), (x3, y3) = bottom
    (x4, _), (x5, _) = side
    signed_double_area = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    return signed_double_area * (x5 - x4) / torque_scale**3


def face(direction, angle=2.0, low=None, high=None):
    region = {"normal": {"direction": list(direction), "angle": angle}}
    if low is not None:
        region["box"] = {"min": list(low), "max": list(high)}
    return region


def block_job(clamps=True, starts=2, max_iterations=60, **fixture):
    """A 3-2-1 fixture job on the rounded block (superquadric radii 50, 30, 20, exponents 0.1)."""
    groups = [
        {"role": "locator", "count": 3, "regions": [face((0, 0, -1), 2.0, (-30, -15, -25), (30, 15, -15))]},
        {"role": "locator", "count": 2, "regions": [face((0, -1, 0), 2.0, (-30, -35, -10), (30, -25, 10))]},
        {"role": "locator", "count": 1, "regions": [face((-1, 0, 0), 2.0, (-55, -15, -10), (-45, 15, 10))]},
    ]
    if clamps:
        groups += [
            {"role": "clamp", "count": 1, "regions": [face((0, 0, 1), 2.0, (-30, -15, 15), (30, 15, 25))]},
            {"role": "clamp", "count": 1, "regions": [face((0, 1, 0), 2.0, (-30, 25, -10), (30, 35, 10))]},
            {"role": "clamp", "count": 1, "regions": [face((1, 0, 0), 2.0, (45, -15, -10), (55, 15, 10))]},
        ]
    section = {"groups": groups}
    if not clamps:
        section["min_margin"] = None  # six locators cannot hold the part
    section.update(fixture)
    return {
        "object": {"superquadric": {"radii": [A, B, C], "exponents": [0.1, 0.1]}},
        "quality": "d_optimality",
        "torque_scale": 50.0,
        "fixture": section,
        "search": {"starts": starts, "seed": 0, "max_iterations": max_iterations},
        "output": {"keep": 2},
    }
