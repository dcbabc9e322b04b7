"""Montana's contact kinematics for a smooth object and a smooth (spherical) fingertip.

Conventions (Murray, Li and Sastry, *A Mathematical Introduction to Robotic Manipulation*,
Sec. 5.2, the paper's [29]):

- A surface chart ``X(u, v)`` in the body's own frame gives the *Gauss frame* at a point:
  ``x = X_u / |X_u|``, ``n`` the outward unit normal, ``y = n x x`` (right-handed; no need for an
  orthogonal chart). The **metric form** is ``M = [x y]^T [X_u X_v]`` (2 x 2, so that the contact
  point's velocity has frame components ``M alpha_dot``), the **curvature form**
  ``K = [x y]^T Dn [x y]`` (Dn the derivative of the normal field) and the **torsion form**
  ``T = y^T [x_u x_v] M^-1`` (1 x 2). For the latitude/longitude chart of a sphere of radius R,
  ``M = diag(R, -R cos u)``, ``K = I / R``, ``T = (0, -tan u / R)``.
- At a contact the object frame ``L_o`` and the fingertip frame ``L_f`` share the origin, have
  opposite normals, and ``[x_f y_f] = [x_o y_o] R_psi`` with the paper's
  ``R_psi = [[cos psi, -sin psi], [-sin psi, -cos psi]]`` (a reflection, ``R_psi^2 = I``).
- The relative motion is the body velocity of ``L_f`` relative to ``L_o`` (the finger relative to
  the object), expressed in ``L_f``: ``(v_x, v_y, v_z, omega_x, omega_y, omega_z)``.

Montana's equations (MLS Theorem 5.3), with ``K~_o = R_psi K_o R_psi``, ``K~_f = R_psi K_f R_psi``:

    M_f alpha_f_dot = (K_f + K~_o)^-1 ((-omega_y, omega_x) - K~_o (v_x, v_y))
    M_o alpha_o_dot = R_psi (K_f + K~_o)^-1 ((-omega_y, omega_x) + K_f (v_x, v_y))
    psi_dot = omega_z + T_f M_f alpha_f_dot + T_o M_o alpha_o_dot,      v_z = 0.

For pure rolling (no slip, no spin) the inversion is
``(-omega_y, omega_x) = R_psi (K_o + K~_f) M_o alpha_o_dot`` -- the paper writes the left side as
``(omega_x, omega_y)``; see docs/servo.md for this departure.

Every function is vectorised over the k contacts: arrays carry a leading axis of length k.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SurfaceError
from ..surfaces import Sphere
from ..vectors import cross

# The chart is refused where |X_u x X_v| < CHART_LIMIT * size^2 (for a sphere: |cos u| < CHART_LIMIT,
# within about 0.57 degrees of a pole), where M^-1 would amplify every rate by more than 1 / CHART_LIMIT.
CHART_LIMIT = 1e-2


@dataclass(frozen=True, eq=False)
class ContactForms:
    """The geometry of k contact points on one surface, in the surface's own frame.

    Attributes
    ----------
    points : (k, 3) float
        ``X(alpha)``.
    frames : (k, 3, 3) float
        Gauss frames, columns ``x, y, n`` (n the outward normal).
    jacobian : (k, 3, 2) float
        ``[X_u X_v]``.
    metric : (k, 2, 2) float
        Metric form M.
    metric_inverse : (k, 2, 2) float
        ``M^-1``.
    curvature : (k, 2, 2) float
        Curvature form K (1 / length).
    torsion : (k, 2) float
        Torsion form T (1 / length).
    """

    points: np.ndarray
    frames: np.ndarray
    jacobian: np.ndarray
    metric: np.ndarray
    metric_inverse: np.ndarray
    curvature: np.ndarray
    torsion: np.ndarray

    @property
    def normals(self) -> np.ndarray:
        return self.frames[:, :, 2]


def contact_forms(surface, coords, which: str = "surface") -> ContactForms:
    """Gauss frame, metric, curvature and torsion forms at (k, 2) surface coordinates.

    ``surface`` is a chart surface (``chart`` with second derivatives and ``at_coords``, e.g.
    :class:`~graspplan.surfaces.Sphere`). Raises SurfaceError near a singular point of the chart
    (the poles ``u = +-pi/2`` of the latitude/longitude chart), naming ``which`` surface.
    Spheres take the closed form :func:`sphere_forms` (the same numbers, checked by the tests).
    """
    if isinstance(surface, Sphere):
        return sphere_forms(surface.radius, coords, which)
    return chart_forms(surface, coords, which)


def pole_error(index: int, u: float, v: float, which: str) -> SurfaceError:
    """The SurfaceError for contact ``index`` at (u, v) on the ``which`` surface, at a pole."""
    return SurfaceError(
        f"contact {index} is at ({u:.6g}, {v:.6g}) on the {which}, where its (u, v) chart is singular "
        f"(a pole u = +-pi/2); keep the contacts away from the poles"
    )


def _pole_error(coords, bad, which):
    i = int(np.flatnonzero(bad)[0])
    u, v = coords[i]
    return pole_error(i, u, v, which)


def chart_forms(surface, coords, which: str = "surface") -> ContactForms:
    """:func:`contact_forms` for any chart surface, from ``surface.chart`` and ``at_coords``."""
    coords = np.asarray(coords, dtype=float)
    X, Xu, Xv, Xuu, Xuv, _ = surface.chart(coords)
    with np.errstate(invalid="ignore", over="ignore"):
        finite = np.isfinite(np.concatenate([X, Xu, Xv, Xuu, Xuv], axis=1)).all(axis=1)
        area = np.linalg.norm(cross(Xu, Xv), axis=1)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        u, v = coords[i]
        raise SurfaceError(
            f"contact {i} is at ({u:.6g}, {v:.6g}) on the {which}, where its (u, v) chart has no finite "
            f"second derivatives (a seam of a superquadric chart); servoing needs a smooth chart there"
        )
    bad = ~(area >= CHART_LIMIT * surface.size**2)
    if bad.any():
        raise _pole_error(coords, bad, which)
    sample = surface.at_coords(coords)
    n = sample.normals
    length = np.linalg.norm(Xu, axis=1)
    x = Xu / length[:, None]
    y = cross(n, x)
    frames = np.stack([x, y, n], axis=2)
    tangent = frames[:, :, :2]
    jacobian = np.stack([Xu, Xv], axis=2)
    metric = np.einsum("kai,kaj->kij", tangent, jacobian)
    curvature = np.einsum("kai,kab,kbj->kij", tangent, sample.shape, tangent)
    # y . d x / d alpha_j = y . (X_u)_j / |X_u| (the part of (X_u)_j along x drops out)
    twist = np.stack([np.sum(y * Xuu, axis=1), np.sum(y * Xuv, axis=1)], axis=1) / length[:, None]
    metric_inverse = inverse2(metric)
    torsion = np.einsum("ki,kij->kj", twist, metric_inverse)
    return ContactForms(X, frames, jacobian, metric, metric_inverse, curvature, torsion)


def sphere_forms(radius: float, coords, which: str = "surface", check: bool = True) -> ContactForms:
    """:func:`contact_forms` of a sphere of radius R in closed form (the servo loop's fast path).

    ``x = (-su cv, -su sv, cu)``, ``y = (sv, -cv, 0)``, ``n = (cu cv, cu sv, su)``,
    ``M = diag(R, -R cu)``, ``K = I / R``, ``T = (0, -tan u / R)``. ``radius`` may be one per row;
    ``check=False`` skips the pole check (done by the caller).
    """
    coords = np.asarray(coords, dtype=float)
    cosine, sine = np.cos(coords), np.sin(coords)
    cu, su = cosine[:, 0], sine[:, 0]
    if check and not (np.abs(cu) >= CHART_LIMIT).all():
        raise _pole_error(coords, ~(np.abs(cu) >= CHART_LIMIT), which)
    k = len(cu)
    scalar = np.ndim(radius) == 0
    R = float(radius) if scalar else np.asarray(radius, dtype=float)
    Rc = R if scalar else R[:, None]
    ring = np.empty((k, 2))  # (cv, sv)
    ring[:, 0], ring[:, 1] = cosine[:, 1], sine[:, 1]
    frames = np.empty((k, 3, 3))
    frames[:, :2, 0] = -su[:, None] * ring
    frames[:, 2, 0] = cu
    frames[:, 0, 1], frames[:, 1, 1], frames[:, 2, 1] = ring[:, 1], -ring[:, 0], 0.0
    frames[:, :2, 2] = cu[:, None] * ring
    frames[:, 2, 2] = su
    points = Rc * frames[:, :, 2]
    jacobian = np.empty((k, 3, 2))
    jacobian[:, :, 0] = Rc * frames[:, :, 0]
    jacobian[:, :, 1] = (-R * cu)[:, None] * frames[:, :, 1]
    metric = np.zeros((k, 2, 2))
    metric[:, 0, 0] = R
    metric[:, 1, 1] = -R * cu
    metric_inverse = np.zeros((k, 2, 2))
    metric_inverse[:, 0, 0] = 1.0 / R
    metric_inverse[:, 1, 1] = 1.0 / metric[:, 1, 1]
    torsion = np.zeros((k, 2))
    torsion[:, 1] = -su / (R * cu)
    if scalar:
        curvature = _sphere_curvature(R, k)
    else:
        curvature = np.zeros((k, 2, 2))
        curvature[:, 0, 0] = curvature[:, 1, 1] = 1.0 / R
    return ContactForms(points, frames, jacobian, metric, metric_inverse, curvature, torsion)


def sphere_pair_forms(object_radius: float, finger_radius: float, object_coords, finger_coords):
    """Object and fingertip forms of k sphere-on-sphere contacts in one :func:`sphere_forms` call
    (the servo loop's fast path): ``(object ContactForms, fingertip ContactForms)``."""
    k = len(object_coords)
    coords = np.concatenate([object_coords, finger_coords])
    radius = np.repeat([float(object_radius), float(finger_radius)], k)
    both = sphere_forms(radius, coords, check=False)
    bad = ~(np.abs(both.frames[:, 2, 0]) >= CHART_LIMIT)  # |cos u|
    if bad.any():
        for which, part, flags in (("object", object_coords, bad[:k]), ("fingertip", finger_coords, bad[k:])):
            if flags.any():
                raise _pole_error(np.asarray(part, dtype=float), flags, which)
    fields = ("points", "frames", "jacobian", "metric", "metric_inverse", "curvature", "torsion")
    first = ContactForms(*(getattr(both, name)[:k] for name in fields))
    second = ContactForms(*(getattr(both, name)[k:] for name in fields))
    return first, second


_CURVATURES: dict = {}


def _sphere_curvature(radius: float, count: int) -> np.ndarray:
    """``I / R`` for k contacts, shared and read-only (it never changes)."""
    key = (radius, count)
    value = _CURVATURES.get(key)
    if value is None:
        if len(_CURVATURES) > 64:
            _CURVATURES.clear()
        value = np.broadcast_to(np.eye(2) / radius, (count, 2, 2)).copy()
        value.setflags(write=False)
        _CURVATURES[key] = value
    return value


_COFACTOR_SIGNS = np.array([[1.0, -1.0], [-1.0, 1.0]])


def inverse2(A) -> np.ndarray:
    """Inverses of (k, 2, 2) matrices in closed form."""
    det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    return A[:, ::-1, ::-1].transpose(0, 2, 1) * _COFACTOR_SIGNS / det[:, None, None]


def coordinate_gradient(forms: ContactForms, grad_points, grad_normals) -> np.ndarray:
    """Chain a gradient w.r.t. points and outward normals to the coordinates (u, v): (k, 2).

    ``J^T g_p + (dn/dalpha)^T g_n`` with ``J = [x y] M`` and ``dn/dalpha = [x y] K M`` (the
    Weingarten equation); the same as ``Surface.coordinate_gradient`` (checked by the tests),
    without re-evaluating the chart.
    """
    tangent = forms.frames[:, :, :2]
    inner = np.einsum("kai,ka->ki", tangent, grad_points) + np.einsum(
        "kji,kaj,ka->ki", forms.curvature, tangent, grad_normals
    )
    return np.einsum("kji,kj->ki", forms.metric, inner)


def contact_rotation(angle) -> np.ndarray:
    """The paper's ``R_psi = [[c, -s], [-s, -c]]`` for (k,) angles: (k, 2, 2)."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    out = np.empty(angle.shape + (2, 2))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, -s, -c
    return out


def contact_rotation3(angle) -> np.ndarray:
    """``R_psi`` as the rotation taking L_o to L_f: ``[[c, -s, 0], [-s, -c, 0], [0, 0, -1]]``."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(angle.shape + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, -s, -c
    out[..., 2, 2] = -1.0
    return out


_QUARTER_TURN = np.array([1.0, -1.0])  # (a, b) -> (b, -a) after reversing
_QUARTER_TURN_BACK = np.array([-1.0, 1.0])  # (a, b) -> (-b, a) after reversing


def _matvec(A, b):
    return np.einsum("kij,kj->ki", A, b)


def relative_curvature(obj: ContactForms, finger: ContactForms, rotation) -> np.ndarray:
    """``K_o + K~_f`` with ``K~_f = R_psi K_f R_psi`` (L_o components), (k, 2, 2)."""
    return obj.curvature + rotation @ finger.curvature @ rotation


def rolling_velocity(obj: ContactForms, finger: ContactForms, angle, object_rates, rotation=None) -> np.ndarray:
    """Rolling velocities ``(omega_x, omega_y)`` in L_f that move the object contacts at
    ``object_rates`` (k, 2) = ``alpha_o_dot`` (pure rolling: no slip, no spin).

    ``(-omega_y, omega_x) = R_psi (K_o + K~_f) M_o alpha_o_dot``. Units: rad / s when the rates are.
    ``rotation``: ``R_psi`` (k, 2, 2) when already at hand.
    """
    if rotation is None:
        rotation = contact_rotation(angle)
    rolling = _matvec(rotation @ relative_curvature(obj, finger, rotation), _matvec(obj.metric, object_rates))
    return rolling[:, ::-1] * _QUARTER_TURN


def contact_rates(obj: ContactForms, finger: ContactForms, angle, relative_twist, rotation=None):
    """Montana's forward equations: ``(alpha_o_dot, alpha_f_dot, psi_dot)`` from the relative twist.

    Parameters
    ----------
    obj, finger : ContactForms
        Object and fingertip geometry at the k contacts.
    angle : (k,) float
        Contact angles psi.
    relative_twist : (k, 6) float
        ``(v_x, v_y, v_z, omega_x, omega_y, omega_z)`` of L_f relative to L_o, in L_f (length / s,
        rad / s). ``v_z`` is ignored (it must be 0 for the contact to persist).
    rotation : (k, 2, 2) float, optional
        ``R_psi`` when already at hand.

    Returns
    -------
    object_rates, finger_rates : (k, 2) float
    angle_rate : (k,) float
    """
    if rotation is None:
        rotation = contact_rotation(angle)
    v = relative_twist[:, :2]
    omega = relative_twist[:, 3:]
    rolling = omega[:, 1::-1] * _QUARTER_TURN_BACK  # (-omega_y, omega_x)
    tilde_o = rotation @ obj.curvature @ rotation
    inverse = inverse2(finger.curvature + tilde_o)
    finger_velocity = _matvec(inverse, rolling - _matvec(tilde_o, v))  # M_f alpha_f_dot
    object_velocity = _matvec(rotation @ inverse, rolling + _matvec(finger.curvature, v))  # M_o alpha_o_dot
    object_rates = _matvec(obj.metric_inverse, object_velocity)
    finger_rates = _matvec(finger.metric_inverse, finger_velocity)
    twisting = (finger.torsion * finger_velocity).sum(axis=1) + (obj.torsion * object_velocity).sum(axis=1)
    angle_rate = omega[:, 2] + twisting
    return object_rates, finger_rates, angle_rate
