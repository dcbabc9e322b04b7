"""Test helpers for the margin, g3 and certificate tests: random contact sets, rotations and
central finite differences along a direction of points and (tangential) normals."""

from __future__ import annotations

import numpy as np

from graspplan.contacts import ContactSet
from graspplan.quality.margin import solve_margin


def random_unit(rng, k):
    v = rng.normal(size=(k, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def ellipsoid_contacts(rng, k, model="pcwf", mu=0.6, torsion_mu=0.3, radii=(1.0, 1.5, 2.0), torque_scale=1.3):
    """k random contacts on an ellipsoid, with its outward normals."""
    radii = np.asarray(radii, dtype=float)
    direction = random_unit(rng, k)
    points = direction * radii
    normals = points / radii**2
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return ContactSet.uniform(points, normals, model, mu, torsion_mu, torque_scale)


def contacts_with(rng, k, model, force_closure, tries=200, clearance=1e-3, **options):
    """A random ellipsoid contact set that is (or is not) force closure, with its margin at least
    ``clearance`` away from 0."""
    for _ in range(tries):
        contacts = ellipsoid_contacts(rng, k, model, **options)
        solution = solve_margin(contacts)
        if solution.force_closure == force_closure and abs(solution.value) > clearance:
            return contacts
    raise AssertionError(f"no {'' if force_closure else 'non-'}force-closure set of {k} {model} contacts found")


def move(contacts, dp, dn, h):
    """Contacts moved by h (dp, dn); the normals stay unit (dn tangential, renormalised)."""
    normals = contacts.normals + h * dn
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return contacts.replace(contacts.points + h * dp, normals)


def random_direction(rng, contacts):
    dp = rng.normal(size=(contacts.count, 3))
    dn = rng.normal(size=(contacts.count, 3))
    dn -= np.sum(dn * contacts.normals, axis=1, keepdims=True) * contacts.normals
    return dp, dn


def directional_difference(function, contacts, dp, dn, h=1e-6):
    """Central difference of ``function(contacts)`` along (dp, dn)."""
    return (function(move(contacts, dp, dn, h)) - function(move(contacts, dp, dn, -h))) / (2 * h)


def directional_gradient(evaluation, dp, dn):
    return float(np.sum(evaluation.grad_points * dp) + np.sum(evaluation.grad_normals * dn))
