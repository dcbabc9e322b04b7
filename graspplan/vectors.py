"""Row-wise 3-vector operations: the one home of cross products and tangent frames.

Tangent frames come in two constructions, both here: :func:`tangent_frames` (a fixed helper axis
projected onto the tangent plane; the margin's cone rows, the flow's sampling axes, the fixture's
cone rows and pin circles) and :func:`tangent_bases` (LAPACK's completion of the normal to an
orthonormal basis; the epsilon family's support-function rows and inscribed pyramids). They differ
by a rotation about the normal. Nothing that is exact depends on which (the cones are round), but
the pyramids' edges and the compiled polish's last digits do, so the epsilon family keeps its own
(tests/test_vectors.py pins both).

Measured (``python benchmarks/bench_vectors.py``): a cross product as one ``einsum`` with the
Levi-Civita symbol is about twice as fast as stacking components for a few rows (the servo loop's
2-3 fingers, a contact set), and stacking components is several times faster from a few dozen
rows on (meshes, batches of directions); ``numpy.cross`` is slower than both at every size.
:func:`cross` takes whichever is faster for the size it gets; both give the same bits.
"""

from __future__ import annotations

import numpy as np

#: Levi-Civita symbol: ``cross(a, b)_i = eps_ijk a_j b_k``
_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0
#: up to this many rows the einsum is the faster route (bench_vectors.py)
EINSUM_ROWS = 16


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays (broadcasting like ``numpy.cross``)."""
    if not isinstance(a, np.ndarray):
        a = np.asarray(a, dtype=float)
    if not isinstance(b, np.ndarray):
        b = np.asarray(b, dtype=float)
    if a.size <= 3 * EINSUM_ROWS and b.size <= 3 * EINSUM_ROWS:  # cheap: no shape arithmetic on the fast path
        return np.einsum("ijk,...j,...k->...i", _LEVI_CIVITA, a, b)
    return cross_by_components(a, b)


def cross_by_components(a: np.ndarray, b: np.ndarray, shape=None) -> np.ndarray:
    """The cross product by stacking its three components (the route for many rows)."""
    if shape is None:
        shape = a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(shape)
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def cross_matrix(p: np.ndarray) -> np.ndarray:
    """The matrix ``[p]x`` with ``[p]x a = p x a``; (3,) -> (3, 3), (k, 3) -> (k, 3, 3)."""
    p = np.asarray(p, dtype=float)
    out = np.zeros(p.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -p[..., 2], p[..., 1]
    out[..., 1, 0], out[..., 1, 2] = p[..., 2], -p[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -p[..., 1], p[..., 0]
    return out


def tangent_frames(normals: np.ndarray) -> np.ndarray:
    """Two orthonormal tangent vectors completing each unit vector to a right-handed frame.

    Parameters
    ----------
    normals : array-like, shape (k, 3)
        Unit vectors.

    Returns
    -------
    (k, 2, 3) float
        ``frames[i, 0]``: the first of ``e_x`` (or ``e_y`` where ``|n_x| >= 0.9``) projected onto
        the plane normal to ``n_i`` and normalised; ``frames[i, 1] = n_i x frames[i, 0]``.
    """
    normals = np.asarray(normals, dtype=float)
    helper = np.where(np.abs(normals[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    first = helper - np.sum(helper * normals, axis=1, keepdims=True) * normals
    first /= np.linalg.norm(first, axis=1, keepdims=True)
    second = cross(normals, first)
    return np.stack([first, second], axis=1)


def tangent_bases(normals: np.ndarray) -> np.ndarray:
    """Orthonormal bases (k, 3, 2) of the planes normal to unit vectors (k, 3): the last two left
    singular vectors of each normal (one batched SVD), the epsilon family's tangent bases."""
    normals = np.asarray(normals, dtype=float)
    return np.linalg.svd(normals[:, :, None], full_matrices=True)[0][:, :, 1:]


def first_positive_root(a, b, c):
    """Smallest positive root of ``a - 2 b s + c s^2`` (a > 0), ``inf`` where there is none."""
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        quadratic = np.abs(c) > 1e-300
        first = np.where(quadratic, (b - root) / c, a / (2.0 * b))
        second = np.where(quadratic, (b + root) / c, np.inf)
    low, high = np.minimum(first, second), np.maximum(first, second)
    best = np.where(low > 0, low, np.where(high > 0, high, np.inf))
    return np.where(disc >= 0, best, np.inf)
