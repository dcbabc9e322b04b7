"""Shared test helpers: random contact sets and central finite differences on points/normals."""

from __future__ import annotations

import numpy as np

from graspplan.contacts import ContactSet


def random_unit(rng, k):
    v = rng.normal(size=(k, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def sphere_contacts(rng, k, model="pcwf", mu=0.6, torsion_mu=0.3, radius=1.0, torque_scale=1.0):
    """k random contacts on a sphere (outward normals = radial directions)."""
    n = random_unit(rng, k)
    return ContactSet.uniform(radius * n, n, model, mu, torsion_mu, torque_scale)


def rotate_normal(n, tangent, h):
    """Unit normal moved by h along a tangent vector (first order: n + h tangent)."""
    moved = n + h * tangent
    return moved / np.linalg.norm(moved)


def directional_fd(function, contacts, dp, dn, h=1e-6):
    """Central difference of function(contacts) along (dp, dn), dn tangential to the normals."""

    def at(s):
        normals = np.array([rotate_normal(contacts.normals[i], dn[i], s) for i in range(contacts.count)])
        return function(contacts.replace(contacts.points + s * dp, normals))

    return (at(h) - at(-h)) / (2 * h)


def random_direction(rng, contacts):
    dp = rng.normal(size=(contacts.count, 3))
    dn = rng.normal(size=(contacts.count, 3))
    dn -= np.sum(dn * contacts.normals, axis=1, keepdims=True) * contacts.normals
    return dp, dn
