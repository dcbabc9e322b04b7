"""The classical heuristics of Sec. III: finger distance and squared triangle area."""

from __future__ import annotations

import numpy as np

from ..contacts import ContactSet
from ..vectors import cross
from .base import Evaluation, QualityFunction, Sense, register


@register
class Distance(QualityFunction):
    """Two-finger ``E = |X1 - X2|^2 / 2`` (eq. 7), maximal at antipodal grasps."""

    name = "distance"
    sense = Sense.MAXIMISE
    counts = (2, 2)

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        difference = contacts.points[0] - contacts.points[1]
        value = 0.5 * float(difference @ difference)
        if not gradient:
            return Evaluation(value)
        grad_p = np.stack([difference, -difference])
        return Evaluation(value, grad_p, np.zeros((2, 3)))


@register
class TriangleArea(QualityFunction):
    """Squared area of the three contacts' triangle, ``|a x b|^2 / 4`` with ``a = X3 - X1``,
    ``b = X2 - X1`` (Sec. III); maximal at the symmetric grasp on a sphere."""

    name = "triangle_area"
    sense = Sense.MAXIMISE
    counts = (3, 3)

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        p = contacts.points
        a, b = p[2] - p[0], p[1] - p[0]
        c = cross(a, b)
        value = 0.25 * float(c @ c)
        if not gradient:
            return Evaluation(value)
        da = 0.5 * cross(b, c)
        db = 0.5 * cross(c, a)
        grad_p = np.stack([-da - db, db, da])
        return Evaluation(value, grad_p, np.zeros((3, 3)))
