"""Closed forms of the exact friction cones (MATH.md section 2), contact by contact.

Each contact's variables ``x_i`` sit at ``contacts.offsets[i]`` in the stacked force vector:
FPC ``[c]`` (force ``c nu``), PCWF ``[f]`` (f in R^3, world frame), SFCE ``[f, tau]`` (tau the moment
about the inward normal ``nu``). With ``s = nu . f`` (normal part) and ``f_t = f - s nu`` (tangential
part) the cones are

    FPC   c >= 0
    PCWF  |f_t| <= mu s
    SFCE  sqrt(|f_t|^2 / mu^2 + tau^2 / mu_t^2) <= s

The same functions serve forces (``x``) and dual vectors (``c = G^T d``, the per-contact gradient of a
linear function ``d^T G x``). Every function takes the stacked vector (n,) and returns per-contact
arrays, so callers never need a tangent frame.
"""

from __future__ import annotations

import numpy as np

from .contacts import ContactModel, ContactSet


def components(contacts: ContactSet, x: np.ndarray):
    """Normal part, tangential part and torsion of every contact.

    Returns
    -------
    s : (k,) float
        Normal component ``nu . f`` (``c`` for FPC).
    tangential : (k, 3) float
        ``f - s nu`` (zero for FPC).
    torsion : (k,) float
        ``tau`` for SFCE, 0 otherwise.
    """
    k = contacts.count
    nu = -contacts.normals
    offsets = contacts.offsets
    force = np.zeros((k, 3))
    torsion = np.zeros(k)
    for i, model in enumerate(contacts.models):
        j = offsets[i]
        if model is ContactModel.FPC:
            force[i] = x[j] * nu[i]
        else:
            force[i] = x[j : j + 3]
            if model is ContactModel.SFCE:
                torsion[i] = x[j + 3]
    s = np.sum(force * nu, axis=1)
    return s, force - s[:, None] * nu, torsion


def forces(contacts: ContactSet, x: np.ndarray):
    """World-frame contact forces (k, 3) and torsional moments (k,) of a stacked force vector."""
    s, tangential, torsion = components(contacts, x)
    return tangential + s[:, None] * (-contacts.normals), torsion


def _elliptic_norm(contacts: ContactSet, tangential, torsion, dual: bool = False):
    """``sqrt(|f_t|^2 / mu^2 + tau^2 / mu_t^2)`` (or its dual ``sqrt(mu^2 |c_t|^2 + mu_t^2 c_tau^2)``)."""
    mu = contacts.mu
    mt = contacts.torsion_mu
    t = np.linalg.norm(tangential, axis=1)
    norm = np.zeros(contacts.count)
    for i, model in enumerate(contacts.models):
        if model is ContactModel.PCWF:
            norm[i] = mu[i] * t[i] if dual else t[i] / mu[i]
        elif model is ContactModel.SFCE:
            if dual:
                norm[i] = np.hypot(mu[i] * t[i], mt[i] * torsion[i])
            else:
                norm[i] = np.hypot(t[i] / mu[i], torsion[i] / mt[i])
    return norm


def inscribed_radius(contacts: ContactSet, x: np.ndarray) -> np.ndarray:
    """Radius of a Euclidean ball around each ``x_i`` that lies inside ``FC_i`` (negative: outside).

    FPC: ``c``. PCWF: ``(mu s - |f_t|) / sqrt(1 + mu^2)``, the exact distance to the cone's boundary.
    SFCE: ``m (s - N) / sqrt(1 + m^2)`` with ``N`` the elliptic norm and ``m = min(mu, mu_t)``, a lower
    bound on the distance (exact when mu = mu_t): a perturbation of length rho changes ``s`` by at
    most ``|ds|`` and ``N`` by at most ``|d_perp| / m``, and ``|ds| + |d_perp| / m <= rho sqrt(1 + 1/m^2)``.
    """
    s, tangential, torsion = components(contacts, x)
    norm = _elliptic_norm(contacts, tangential, torsion)
    radius = np.empty(contacts.count)
    for i, model in enumerate(contacts.models):
        if model is ContactModel.FPC:
            radius[i] = s[i]
        else:
            m = contacts.mu[i] if model is ContactModel.PCWF else min(contacts.mu[i], contacts.torsion_mu[i])
            radius[i] = m * (s[i] - norm[i]) / np.sqrt(1.0 + m * m)
    return radius


def cone_value(contacts: ContactSet, x: np.ndarray) -> np.ndarray:
    """``s - N(x_i)`` per contact: >= 0 exactly inside the cone (N = 0 for FPC)."""
    s, tangential, torsion = components(contacts, x)
    return s - _elliptic_norm(contacts, tangential, torsion)


def polar_margin(contacts: ContactSet, c: np.ndarray) -> np.ndarray:
    """``-max { c_i . x_i : x_i in FC_i, s_i <= 1 }`` per contact, for dual vectors ``c = G^T d``.

    ``>= 0`` exactly when ``c_i`` lies in the polar cone of ``FC_i`` (``c_i . x_i <= 0`` for every
    admissible force): ``-(c.nu + mu |c_t|)`` for PCWF, ``-(c.nu + sqrt(mu^2 |c_t|^2 + mu_t^2 c_tau^2))``
    for SFCE, ``-c`` for FPC.
    """
    s, tangential, torsion = components(contacts, c)
    return -(s + _elliptic_norm(contacts, tangential, torsion, dual=True))


def slice_support(contacts: ContactSet, c: np.ndarray):
    """Support of each unit-normal-force slice: ``max { c_i . x_i : x_i in FC_i, s_i <= 1 }``.

    Returns
    -------
    value : (k,) float
        ``max(0, c.nu + dual elliptic norm of the tangential part)``.
    argmax : (n,) float
        A maximiser, stacked like x (zero where the value is 0).
    """
    s, tangential, torsion = components(contacts, c)
    dual = _elliptic_norm(contacts, tangential, torsion, dual=True)
    raw = s + dual
    value = np.maximum(raw, 0.0)
    nu = -contacts.normals
    t = np.linalg.norm(tangential, axis=1)
    argmax = np.zeros(contacts.offsets[-1])
    for i, model in enumerate(contacts.models):
        j = contacts.offsets[i]
        if raw[i] <= 0.0:
            continue
        if model is ContactModel.FPC:
            argmax[j] = 1.0
            continue
        mu = contacts.mu[i]
        if model is ContactModel.PCWF:
            direction = tangential[i] / t[i] if t[i] > 0 else np.zeros(3)
            argmax[j : j + 3] = nu[i] + mu * direction
        else:
            mt = contacts.torsion_mu[i]
            if dual[i] > 0:
                # maximiser of mu^2 c_t.a + mu_t^2 c_tau b over the unit elliptic norm
                argmax[j : j + 3] = nu[i] + mu * mu * tangential[i] / dual[i]
                argmax[j + 3] = mt * mt * torsion[i] / dual[i]
            else:
                argmax[j : j + 3] = nu[i]
    return value, argmax


def project(contacts: ContactSet, y: np.ndarray) -> np.ndarray:
    """Euclidean projection of a stacked vector onto ``FC = FC_1 x ... x FC_k``.

    PCWF in closed form (Moreau): keep inside; 0 in the polar cone; else
    ``((s + mu t) / (1 + mu^2)) (nu + mu e_t)``. FPC: ``max(c, 0)``. SFCE: the elliptic cone has no
    closed form: :func:`project_elliptic`.
    """
    out = np.zeros_like(y, dtype=float)
    s, tangential, torsion = components(contacts, y)
    nu = -contacts.normals
    t = np.linalg.norm(tangential, axis=1)
    for i, model in enumerate(contacts.models):
        j = contacts.offsets[i]
        if model is ContactModel.FPC:
            out[j] = max(y[j], 0.0)
        elif model is ContactModel.PCWF:
            mu = contacts.mu[i]
            if t[i] <= mu * s[i]:
                out[j : j + 3] = y[j : j + 3]
            elif mu * t[i] <= -s[i]:
                pass
            else:
                e_t = tangential[i] / t[i]
                out[j : j + 3] = (s[i] + mu * t[i]) / (1.0 + mu * mu) * (nu[i] + mu * e_t)
        else:
            sp, tp, taup = (float(v) for v in project_elliptic(s[i], t[i], torsion[i], contacts.mu[i], contacts.torsion_mu[i]))
            e_t = tangential[i] / t[i] if t[i] > 0 else np.zeros(3)
            out[j : j + 3] = sp * nu[i] + tp * e_t
            out[j + 3] = taup
    return out


def project_elliptic(s0, a0, b0, mu: float, mt: float, iterations: int = 80):
    """Euclidean projection of ``(s0, a0, b0)`` (arrays, ``a0 >= 0``) onto the soft-finger cone
    ``{ sqrt(a^2 / mu^2 + b^2 / mt^2) <= s }`` (s the normal part, a the tangential magnitude,
    b the torsion). The one home of this projection (support functions and certificates use it).

    Inside: kept. In the polar cone ``sqrt(mu^2 a0^2 + mt^2 b0^2) <= -s0``: 0. Otherwise the KKT
    conditions on the boundary with multiplier lam give ``s = s0 / (1 - lam)``,
    ``a = a0 / (1 + lam / mu^2)``, ``b = b0 / (1 + lam / mt^2)``. The root is sought in s, not in
    lam: with ``lam = 1 - s0 / s`` nothing cancels when s0 is small against the tangential and
    torsional parts (lam -> 1, where a search in lam loses every digit of ``1 - lam``: a
    pure-torsion direction then gave support values 12 % off). ``phi(s) = a^2/mu^2 + b^2/mt^2 - s^2``
    is positive at ``s = max(s0, 0)`` and negative beyond the projection's s, which is at most
    ``|(s0, a0, b0)|``; bisection there, to the last bits.

    Returns
    -------
    s, a, b : arrays like s0
    """
    s0, a0, b0 = (np.asarray(v, dtype=float) for v in np.broadcast_arrays(s0, a0, b0))
    # the projection is positively homogeneous: work on the input scaled to a largest part of 1,
    # so that no square under- or overflows (parts of 1e-240 or 1e200 project like the rest)
    scale = np.maximum(np.maximum(np.abs(s0), np.abs(a0)), np.abs(b0))
    scale = np.where(scale > 0, scale, 1.0)
    s0, a0, b0 = s0 / scale, a0 / scale, b0 / scale
    d1, d2 = 1.0 / mu**2, 1.0 / mt**2
    inside = np.hypot(a0 / mu, b0 / mt) <= s0
    polar = np.hypot(a0 * mu, b0 * mt) <= -s0
    boundary = ~inside & ~polar

    def parts(s):
        lam = 1.0 - np.divide(s0, s, out=np.full_like(s, -np.inf), where=s > 0)
        return a0 / (1.0 + lam * d1), b0 / (1.0 + lam * d2)

    lo = np.maximum(s0, 0.0)
    hi = np.sqrt(s0 * s0 + a0 * a0 + b0 * b0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            a, b = parts(mid)
            positive = a * a * d1 + b * b * d2 - mid * mid > 0
            lo = np.where(positive, mid, lo)
            hi = np.where(positive, hi, mid)
        s = 0.5 * (lo + hi)
        a, b = parts(s)
    # s = 0 only where the input was 0 (then inside); a non-finite part cannot come out of a finite input
    s = np.where(inside, s0, np.where(boundary, s, 0.0)) * scale
    a = np.where(inside, a0, np.where(boundary, a, 0.0)) * scale
    b = np.where(inside, b0, np.where(boundary, b, 0.0)) * scale
    return s, a, b