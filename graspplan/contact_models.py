"""The contact models and everything that differs between them, each model in one place.

``ContactModel`` names the paper's three models (Sec. II-A); ``ContactModel.behaviour`` (or
``MODELS[model]``) is the object that holds what the model means: its number of force variables,
its wrench columns of the grasp map, its cone in closed form (membership, inscribed radius,
elliptic norm and dual norm, projection, the support of its unit-normal-force slice), its cone code
for the conic solvers, its log-det barrier and conjugate for the analytic centre, its inscribed
pyramid for the epsilon bracket, its Lipschitz constant for certificates and the friction fields a
result records. No other module compares against a model (tests/test_architecture.py): callers
loop over contacts, or over groups of contacts of one model (:func:`groups`) where they are
vectorised, and call the object. Adding a model is adding a class here.

Conventions (MATH.md sections 1-2): ``nu`` is the inward unit normal, a contact's variables
``x_i`` are FPC ``[c]`` (force ``c nu``), PCWF ``[f]``, SFCE ``[f, tau]``; ``s = nu . f`` is the
normal part, ``f_t = f - s nu`` the tangential part and ``t = |f_t|``. Array arguments named like
``mu``, ``t`` or ``s`` are per contact of one group, shape (kg,).
"""

from __future__ import annotations

import abc
import enum
import functools

import numpy as np

from .cone_codes import NONNEG, SOC
from .elliptic_cone import project_elliptic
from .vectors import cross, cross_matrix, first_positive_root

_EYE3 = np.eye(3)
_EYE3.setflags(write=False)
#: codes of the compiled L2 projection (quality/epsilon/l2_kernels.py)
L2_FRICTIONLESS, L2_FRICTION = 0, 1


class ContactModel(str, enum.Enum):
    """The paper's three contact models (Sec. II-A)."""

    FPC = "fpc"  # frictionless point contact
    PCWF = "pcwf"  # point contact with friction
    SFCE = "sfce"  # soft finger, elliptic approximation

    @property
    def behaviour(self) -> "ContactBehaviour":
        """The object holding everything that differs between models."""
        return MODELS[self]

    @property
    def size(self) -> int:
        """Number of force variables ``n_i`` of one contact."""
        return MODELS[self].size


class ContactBehaviour(abc.ABC):
    """What one contact model means; one instance per model in :data:`MODELS`.

    Attributes
    ----------
    size : int
        Force variables per contact.
    frictions : tuple of str
        The friction fields the model needs (``mu``, ``torsion_mu``), as a result records them.
    cone_kind : int
        The conic form's cone code of the model's cone (:mod:`graspplan.cone_codes`).
    barrier_degree : int
        The degree of its log-det barrier (1 for a half-line, 2 for a Lorentz cone).
    l2_kernel_code : int or None
        Its code in the compiled L2 support values; None where numpy computes them.
    l1_pyramid : bool
        Whether inscribed pyramids give the L1 bracket's lower bound (the slice's support points
        lie on circles; a soft finger's also on its torsion axis, where the hull is refined instead).
    """

    size: int
    frictions: tuple
    cone_kind: int
    barrier_degree: int
    l2_kernel_code: int | None
    l1_pyramid: bool

    # -- contacts and the grasp map --------------------------------------------------------------
    @abc.abstractmethod
    def check_friction(self, mu: float, torsion_mu: float) -> str | None:
        """Why the friction coefficients do not fit the model (None when they do)."""

    @abc.abstractmethod
    def wrench_columns(self, G: np.ndarray, columns: np.ndarray, p: np.ndarray, nu: np.ndarray, L: float) -> None:
        """Write a group's columns (kg, size) of the grasp map G (6, n), zeros so far, from its
        points and inward normals (kg, 3)."""

    @abc.abstractmethod
    def axis_entries(self, xi: np.ndarray, columns: np.ndarray, nu: np.ndarray) -> None:
        """Write a group's entries of the cone axis xi (each contact's total normal force)."""

    @abc.abstractmethod
    def adjoint(self, C: np.ndarray, c_xi, columns: np.ndarray, p: np.ndarray, nu: np.ndarray, L: float):
        """``(df/dp, df/dnu)`` (kg, 3) of a group for a function with ``df/dG = C`` (6, n) and
        ``df/dxi = c_xi`` (n,) or None (the group's variables at ``columns``)."""

    @abc.abstractmethod
    def dual_residual(self, p, nu, yf, yt, inverse):
        """``|xi_i - G_i^T y|^2`` of one contact for a fixed ``y = (yf, yt)`` (``inverse`` = 1 / L),
        in ``+ - *`` and ``.square()`` only, on 3-lists of any numbers that have them: the global
        search evaluates it on intervals for Problem 4's certified bound
        (:mod:`graspplan.global_search.bounds`)."""

    @abc.abstractmethod
    def dual_slice_parts(self, q, nu, spin, mu: float, torsion_mu: float):
        """``(q . nu, v)`` with ``|v| = N*(q_t, spin)`` the dual elliptic norm (v empty for FPC): the
        slice support before ``max(0, .)`` is ``q . nu + |v|`` for ``q = a + b x p / L``, ``spin =
        b . nu / L`` of a direction ``(a, b)``; ``+ - *`` only (intervals: global_search/radius.py)."""

    # -- the cone in closed form (vectorised over a group of contacts of this model) -------------
    @abc.abstractmethod
    def split(self, blocks: np.ndarray, nu: np.ndarray):
        """Forces (kg, 3) and torsions (kg,) of stacked blocks (kg, size)."""

    @abc.abstractmethod
    def elliptic_norm(self, t, torsion, mu, torsion_mu, dual: bool = False) -> np.ndarray:
        """``N = sqrt(t^2 / mu^2 + tau^2 / mu_t^2)`` (the cone is ``N <= s``) or, ``dual``, the
        dual norm ``sqrt(mu^2 t^2 + mu_t^2 tau^2)`` (the dual cone is ``N* <= s``); (kg,)."""

    @abc.abstractmethod
    def inscribed_radius(self, s, norm, mu, torsion_mu) -> np.ndarray:
        """Radius of a Euclidean ball about the force inside the cone (negative: outside), from
        its normal part and elliptic norm; exact or a lower bound (cones.inscribed_radius)."""

    @abc.abstractmethod
    def cone_lipschitz(self, mu: float, torsion_mu: float) -> float:
        """Lipschitz constant of ``s - N`` in the Euclidean norm."""

    @abc.abstractmethod
    def slice_argmax(self, tangential, torsion, dual, nu, mu, torsion_mu) -> np.ndarray:
        """Maximisers (kg, size) of ``c . x`` over the slice ``{x in FC, s <= 1}`` for dual
        vectors with tangential parts (kg, 3), torsions and dual norms (kg,) (where positive)."""

    @abc.abstractmethod
    def project(self, Y: np.ndarray, nu: np.ndarray, mu: float, torsion_mu: float) -> np.ndarray:
        """Euclidean projection of the rows of Y (m, size) onto one contact's cone."""

    # -- forms for the solvers and the epsilon support function ----------------------------------
    @abc.abstractmethod
    def normal_parts(self, nu: np.ndarray) -> np.ndarray:
        """``nu~`` (kg, size) of a group's normals (kg, 3): selects the normal part, ``nu~ . x = s``."""

    @abc.abstractmethod
    def dual_norm_maps(self, tangents: np.ndarray, mu: np.ndarray, torsion_mu: np.ndarray) -> np.ndarray:
        """``B`` (kg, rows, size) with ``|B c|`` the dual norm of c's tangential and torsional part
        (``tangents`` orthonormal bases (kg, 3, 2) of the tangent planes); rows 0 for FPC. The
        support of the slice is ``max(0, nu~ . c + |B c|)``."""

    @abc.abstractmethod
    def cone_map(self, nu: np.ndarray, frame: np.ndarray, mu: float, torsion_mu: float) -> np.ndarray:
        """``M`` (size, size) with ``FC = { y : M y in K }``, K the standard cone ``cone_kind``
        (``frame`` (2, 3) two orthonormal tangents)."""

    def cone_rotation(self, c: np.ndarray, y: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """``(c_f x y_f) x nu`` (3,): how ``c . y`` changes as the cone turns with its normal
        (zero for a cone that is a half-line of the normal's multiples)."""
        return self.cone_rotations(c[None], y[None], nu[None])[0]

    @abc.abstractmethod
    def cone_rotations(self, c: np.ndarray, y: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """:meth:`cone_rotation` of a group at once: blocks c, y (kg, size), normals (kg, 3) -> (kg, 3)."""

    # -- the analytic centre's barrier ----------------------------------------------------------
    @abc.abstractmethod
    def barrier_matrices(self, nu: np.ndarray, mu: float, torsion_mu: float):
        """``(Q, R = Q^-1)`` with ``D(x) = x^T Q x`` (None, None for a half-line)."""

    @abc.abstractmethod
    def barrier(self, block: np.ndarray, Q, nu: np.ndarray, derivatives: bool = True):
        """``(log D, g, H)`` with the barrier ``-log D`` having gradient ``-g`` and Hessian ``H``
        (g, H None without ``derivatives``); None outside the cone."""

    @abc.abstractmethod
    def barrier_normal_gradient(self, block: np.ndarray, Q, nu: np.ndarray, mu: float) -> np.ndarray:
        """``d(-log D)/d n`` (3,) at fixed x (n the outward normal)."""

    @abc.abstractmethod
    def conjugate_matrices(self, maps: np.ndarray, R):
        """Per group the matrices the conjugate barrier's Hessian needs (``G_i R_i G_i^T``), or None."""

    @abc.abstractmethod
    def add_conjugate(self, block, maps, R, nu, GRG, H):
        """The conjugate barrier at ``u`` blocks (s, kg, size): returns ``(inside (s,), -sum F_i*
        (s,), forces x_i (s, kg, size))`` and subtracts its Hessian part from H (s, 6, 6) in place."""

    @abc.abstractmethod
    def ray_terms(self, v: np.ndarray, xi: np.ndarray, R):
        """Along ``u = xi - s v`` (blocks (m, kg, size) and (kg, size)): ``(limit (m,), slope)``,
        the first s leaving the domain and ``slope(s)`` (m,), this group's part of ``d psi / d s``."""

    # -- the epsilon bracket ---------------------------------------------------------------------
    @abc.abstractmethod
    def pyramid_forces(self, nu, basis, mu, torsion_mu, angles, focus=None, edges: int = 8, levels: int = 12):
        """Forces (size,) of the edges of a pyramid inscribed in the unit-normal-force slice
        (``basis`` (3, 2) tangents, ``angles`` the uniform edge angles, ``focus`` (3,) a tangential
        direction to refine the edges around, where the model does)."""

    def inscribed_polygon(self, nu, basis, mu, angles, focus=None, edges: int = 8, levels: int = 12):
        """Where :meth:`pyramid_forces` are a planar polygon ``c + cos t u + sin t v`` (PCWF): forces
        ``(c (size,), (u, v) (2, size), t (m,))``; None for the other models (a point, a torsion)."""
        return None


# -- the three models -----------------------------------------------------------------------------
class Frictionless(ContactBehaviour):
    """FPC: a scalar ``c >= 0``, force ``c nu``."""

    size = 1
    frictions = ()
    cone_kind = NONNEG
    barrier_degree = 1
    l2_kernel_code = L2_FRICTIONLESS
    l1_pyramid = True

    def check_friction(self, mu, torsion_mu):
        return None

    def wrench_columns(self, G, columns, p, nu, L):
        G[:3, columns[:, 0]] = nu.T
        G[3:, columns[:, 0]] = (cross(p, nu) / L).T

    def axis_entries(self, xi, columns, nu):
        xi[columns[:, 0]] = 1.0

    def dual_residual(self, p, nu, yf, yt, inverse):
        # xi_i = 1, G_i^T y = y_f . nu + y_t . (p x nu) / L
        moment = [p[1] * nu[2] - p[2] * nu[1], p[2] * nu[0] - p[0] * nu[2], p[0] * nu[1] - p[1] * nu[0]]
        along = nu[0] * yf[0] + nu[1] * yf[1] + nu[2] * yf[2]
        turning = moment[0] * yt[0] + moment[1] * yt[1] + moment[2] * yt[2]
        return (1.0 - (along + turning * inverse)).square()

    def dual_slice_parts(self, q, nu, spin, mu, torsion_mu):
        return q[0] * nu[0] + q[1] * nu[1] + q[2] * nu[2], []

    def adjoint(self, C, c_xi, columns, p, nu, L):
        cf, ct = C[:3, columns[:, 0]].T, C[3:, columns[:, 0]].T
        # f = cf.nu + ct.(p x nu)/L; the xi entry is the constant 1: nothing to chain
        return cross(nu, ct) / L, cf + cross(ct, p) / L

    def split(self, blocks, nu):
        return blocks[:, :1] * nu, np.zeros(len(blocks))

    def elliptic_norm(self, t, torsion, mu, torsion_mu, dual=False):
        return np.zeros(len(t))

    def inscribed_radius(self, s, norm, mu, torsion_mu):
        return np.array(s, dtype=float)

    def cone_lipschitz(self, mu, torsion_mu):
        return 1.0

    def slice_argmax(self, tangential, torsion, dual, nu, mu, torsion_mu):
        return np.ones((len(tangential), 1))

    def project(self, Y, nu, mu, torsion_mu):
        return np.maximum(Y, 0.0)

    def normal_parts(self, nu):
        return np.ones((len(nu), 1))

    def dual_norm_maps(self, tangents, mu, torsion_mu):
        return np.zeros((len(tangents), 0, 1))

    def cone_map(self, nu, frame, mu, torsion_mu):
        return np.ones((1, 1))

    def cone_rotations(self, c, y, nu):
        return np.zeros((len(c), 3))

    def barrier_matrices(self, nu, mu, torsion_mu):
        return None, None

    def barrier(self, block, Q, nu, derivatives=True):
        c = block[0]
        if not c > 0:
            return None
        if not derivatives:
            return np.log(c), None, None
        return np.log(c), np.array([1.0 / c]), np.array([[1.0 / (c * c)]])

    def barrier_normal_gradient(self, block, Q, nu, mu):
        return np.zeros(3)

    def conjugate_matrices(self, maps, R):
        return None

    def add_conjugate(self, block, maps, R, nu, GRG, H):
        c = block[..., 0]
        inside = np.all(c > 0, axis=1)
        term = np.sum(1.0 + np.log(c), axis=1)
        if H is not None:
            scaled = maps[None, :, :, 0] / c[..., None]  # (s, kg, 6)
            H -= np.matmul(scaled.transpose(0, 2, 1), scaled)
        return inside, term, (1.0 / c)[..., None]

    def ray_terms(self, v, xi, R):
        u0 = np.broadcast_to(xi[None, :, 0], v[..., 0].shape)
        vv = v[..., 0]
        with np.errstate(divide="ignore"):
            roots = np.where(vv > 0, 1.0 / vv, np.inf)

        def slope(s):
            return -np.sum(vv / (u0 - s[:, None] * vv), axis=1)

        return roots.min(axis=1), slope

    def pyramid_forces(self, nu, basis, mu, torsion_mu, angles, focus=None, edges=8, levels=12):
        return [np.ones(1)]


class _Lorentz(ContactBehaviour):
    """What PCWF and SFCE share: a force in R^3 (and a torsion), a Lorentz cone after scaling,
    a quadratic barrier ``D = x^T Q x``. Each subclass states its own numbers."""

    cone_kind = SOC
    barrier_degree = 2
    torsion: bool  # whether the contact carries a moment about its normal (the 4th variable)

    def wrench_columns(self, G, columns, p, nu, L):
        forces = columns[:, :3]
        G[:3, forces] = _EYE3[:, None, :]  # G[a, column of force axis c] = delta_ac
        G[3:, forces] = (cross_matrix(p) / L).transpose(1, 0, 2)
        if self.torsion:  # the torsion column (0, nu / L)
            G[3:, columns[:, 3]] = (nu / L).T

    def axis_entries(self, xi, columns, nu):
        xi[columns[:, :3]] = nu

    def dual_residual(self, p, nu, yf, yt, inverse):
        # xi_i = nu, G_i^T y = y_f + (y_t x p) / L (+ y_t . nu / L for the torsion column)
        turned = [yt[1] * p[2] - yt[2] * p[1], yt[2] * p[0] - yt[0] * p[2], yt[0] * p[1] - yt[1] * p[0]]
        residual = [nu[c] - yf[c] - turned[c] * inverse for c in range(3)]
        term = residual[0].square() + residual[1].square() + residual[2].square()
        if self.torsion:
            term = term + ((nu[0] * yt[0] + nu[1] * yt[1] + nu[2] * yt[2]) * inverse).square()
        return term

    def dual_slice_parts(self, q, nu, spin, mu, torsion_mu):
        along = q[0] * nu[0] + q[1] * nu[1] + q[2] * nu[2]  # N* = |mu q_t| (PCWF), |(mu q_t, mu_t spin)| (SFCE)
        return along, [(q[c] - along * nu[c]) * mu for c in range(3)] + ([spin * torsion_mu] if self.torsion else [])

    def adjoint(self, C, c_xi, columns, p, nu, L):
        ct = C[3:, columns[:, :3]].transpose(1, 2, 0)  # (kg, m, 3): row m the torque part of column (p x e_m)/L
        # sum_m ct_m.(p x e_m)/L = sum_m p.(e_m x ct_m)/L
        grad_p = cross(_EYE3[None], ct).sum(axis=1) / L
        grad_nu = np.zeros((len(columns), 3))
        if self.torsion:  # the torsion column (0, nu / L)
            grad_nu += C[3:, columns[:, 3]].T / L
        if c_xi is not None:
            grad_nu += c_xi[columns[:, :3]]
        return grad_p, grad_nu

    def cone_rotations(self, c, y, nu):
        return cross(cross(c[:, :3], y[:, :3]), nu)

    def barrier(self, block, Q, nu, derivatives=True):
        a = Q @ block
        D = float(block @ a)
        if not (D > 0 and nu @ block[:3] > 0):
            return None
        if not derivatives:
            return np.log(D), None, None
        return np.log(D), 2.0 * a / D, -2.0 * Q / D + 4.0 * np.outer(a, a) / (D * D)

    def barrier_normal_gradient(self, block, Q, nu, mu):
        D = float(block @ Q @ block)
        f = block[:3]
        s = float(nu @ f)
        return 2.0 * self._axis_weight(mu) * s * f / D  # d/dn = -d/dnu of -log D

    def conjugate_matrices(self, maps, R):
        return np.matmul(np.matmul(maps, R), maps.transpose(0, 2, 1))  # (kg, 6, 6)

    def add_conjugate(self, block, maps, R, nu, GRG, H):
        Ru = np.einsum("kab,skb->ska", R, block)
        q = np.sum(block * Ru, axis=2)
        inside = np.all((q > 0) & (np.sum(nu[None] * block[..., :3], axis=2) > 0), axis=1)
        term = np.sum(np.log(q) + 2.0 - _LOG4, axis=1)
        if H is not None:
            # G_i K_i G_i^T with K_i = 2 R / q - 4 Ru Ru^T / q^2
            GRu = np.einsum("kia,ska->ski", maps, Ru)  # (s, kg, 6)
            H += 2.0 * np.einsum("sk,kij->sij", 1.0 / q, GRG)
            scaled = GRu * (2.0 / q)[..., None]
            H -= np.matmul(scaled.transpose(0, 2, 1), scaled)
        return inside, term, 2.0 * Ru / q[..., None]

    def ray_terms(self, v, xi, R):
        Rx = np.einsum("kab,kb->ka", R, xi)
        a = np.broadcast_to(np.sum(xi * Rx, axis=1), v.shape[:2])
        b = np.einsum("ska,ka->sk", v, Rx)
        c = np.einsum("ska,kab,skb->sk", v, R, v)
        roots = first_positive_root(a, b, c)

        def slope(s):
            q = a - 2.0 * b * s[:, None] + c * s[:, None] ** 2
            return np.sum((-2.0 * b + 2.0 * c * s[:, None]) / q, axis=1)

        return roots.min(axis=1), slope

    @abc.abstractmethod
    def _axis_weight(self, mu: float) -> float:
        """``dD/ds`` per ``2 s`` along the axis, for the barrier's normal gradient."""


class PointWithFriction(_Lorentz):
    """PCWF: ``f`` in R^3 with ``|f_t| <= mu s``."""

    size = 3
    torsion = False
    frictions = ("mu",)
    l2_kernel_code = L2_FRICTION
    l1_pyramid = True

    def check_friction(self, mu, torsion_mu):
        return None if mu > 0 else "mu must be > 0 for pcwf"

    def split(self, blocks, nu):
        return blocks[:, :3], np.zeros(len(blocks))

    def elliptic_norm(self, t, torsion, mu, torsion_mu, dual=False):
        return mu * t if dual else t / mu

    def inscribed_radius(self, s, norm, mu, torsion_mu):
        return mu * (s - norm) / np.sqrt(1.0 + mu * mu)

    def cone_lipschitz(self, mu, torsion_mu):
        return float(np.sqrt(1.0 + 1.0 / mu**2))

    def slice_argmax(self, tangential, torsion, dual, nu, mu, torsion_mu):
        t = np.linalg.norm(tangential, axis=1)
        direction = np.divide(tangential, t[:, None], out=np.zeros_like(tangential), where=t[:, None] > 0)
        return nu + mu[:, None] * direction

    def project(self, Y, nu, mu, torsion_mu):
        """Closed form (Moreau): keep inside; 0 in the polar cone; else
        ``((s + mu t) / (1 + mu^2)) (nu + mu e_t)``."""
        s, tangential, t, e_t = _parts(Y, nu)
        inside = t <= mu * s
        polar = mu * t <= -s
        scale = (s + mu * t) / (1.0 + mu * mu)
        boundary = scale[:, None] * (nu + mu * e_t)
        return np.where(inside[:, None], Y[:, :3], np.where(polar[:, None], 0.0, boundary))

    def normal_parts(self, nu):
        return np.array(nu, dtype=float)

    def dual_norm_maps(self, tangents, mu, torsion_mu):
        return mu[:, None, None] * tangents.transpose(0, 2, 1)

    def cone_map(self, nu, frame, mu, torsion_mu):
        M = np.zeros((3, 3))
        M[0] = nu
        M[1:3] = frame / mu
        return M

    def barrier_matrices(self, nu, mu, torsion_mu):
        axis = np.outer(nu, nu)
        plane = np.eye(3) - axis
        return mu * mu * axis - plane, axis / (mu * mu) - plane

    def _axis_weight(self, mu):
        return 1.0 + mu * mu

    def inscribed_polygon(self, nu, basis, mu, angles, focus=None, edges=8, levels=12):
        if focus is not None and np.linalg.norm(focus @ basis) > 0:
            # an adaptive inscribed polygon: edges at theta* +- (pi / m) 2^-j around the focus
            centre = float(np.arctan2(focus @ basis[:, 1], focus @ basis[:, 0]))
            steps = (np.pi / edges) * 0.5 ** np.arange(1, levels + 1)
            angles = np.concatenate([angles, [centre], centre + steps, centre - steps])
        return nu, mu * basis.T, np.asarray(angles, dtype=float)

    def pyramid_forces(self, nu, basis, mu, torsion_mu, angles, focus=None, edges=8, levels=12):
        angles = self.inscribed_polygon(nu, basis, mu, angles, focus, edges, levels)[2]
        return [nu + mu * (np.cos(angle) * basis[:, 0] + np.sin(angle) * basis[:, 1]) for angle in angles]


class SoftFinger(_Lorentz):
    """SFCE: ``(f, tau)`` with ``sqrt(|f_t|^2 / mu^2 + tau^2 / mu_t^2) <= s``."""

    size = 4
    torsion = True
    frictions = ("mu", "torsion_mu")
    l2_kernel_code = None  # its projection has no closed form: numpy (cones.project_elliptic)
    l1_pyramid = False

    def check_friction(self, mu, torsion_mu):
        if not mu > 0:
            return "mu must be > 0 for sfce"
        return None if torsion_mu > 0 else "torsion_mu must be > 0 for sfce"

    def split(self, blocks, nu):
        return blocks[:, :3], blocks[:, 3].copy()

    def elliptic_norm(self, t, torsion, mu, torsion_mu, dual=False):
        if dual:
            return np.hypot(mu * t, torsion_mu * torsion)
        return np.hypot(t / mu, torsion / torsion_mu)

    def inscribed_radius(self, s, norm, mu, torsion_mu):
        m = np.minimum(mu, torsion_mu)
        return m * (s - norm) / np.sqrt(1.0 + m * m)

    def cone_lipschitz(self, mu, torsion_mu):
        m = min(mu, torsion_mu)
        return float(np.sqrt(1.0 + 1.0 / m**2))

    def slice_argmax(self, tangential, torsion, dual, nu, mu, torsion_mu):
        out = np.zeros((len(tangential), 4))
        out[:, :3] = nu
        positive = dual > 0
        # maximiser of mu^2 c_t.a + mu_t^2 c_tau b over the unit elliptic norm
        scale = np.where(positive, dual, 1.0)
        out[positive, :3] += (mu * mu)[positive, None] * tangential[positive] / scale[positive, None]
        out[positive, 3] = (torsion_mu * torsion_mu * torsion)[positive] / scale[positive]
        return out

    def project(self, Y, nu, mu, torsion_mu):
        """The elliptic cone has no closed form: :func:`project_elliptic`."""
        s, tangential, t, e_t = _parts(Y, nu)
        sp, tp, taup = project_elliptic(s, t, Y[:, 3], mu, torsion_mu)
        out = np.empty((len(Y), 4))
        out[:, :3] = sp[:, None] * nu + tp[:, None] * e_t
        out[:, 3] = taup
        return out

    def normal_parts(self, nu):
        return np.hstack([nu, np.zeros((len(nu), 1))])

    def dual_norm_maps(self, tangents, mu, torsion_mu):
        B = np.zeros((len(tangents), 3, 4))
        B[:, :2, :3] = mu[:, None, None] * tangents.transpose(0, 2, 1)
        B[:, 2, 3] = torsion_mu
        return B

    def cone_map(self, nu, frame, mu, torsion_mu):
        M = np.zeros((4, 4))
        M[0, :3] = nu
        M[1:3, :3] = frame / mu
        M[3, 3] = 1.0 / torsion_mu
        return M

    def barrier_matrices(self, nu, mu, torsion_mu):
        axis = np.outer(nu, nu)
        plane = np.eye(3) - axis
        Q = np.zeros((4, 4))
        R = np.zeros((4, 4))
        Q[:3, :3] = axis - plane / (mu * mu)
        R[:3, :3] = axis - mu * mu * plane
        Q[3, 3] = -1.0 / (torsion_mu * torsion_mu)
        R[3, 3] = -torsion_mu * torsion_mu
        return Q, R

    def _axis_weight(self, mu):
        return 1.0 + 1.0 / (mu * mu)

    def pyramid_forces(self, nu, basis, mu, torsion_mu, angles, focus=None, edges=8, levels=12):
        forces = [np.concatenate([nu + mu * (np.cos(a) * basis[:, 0] + np.sin(a) * basis[:, 1]), [0.0]]) for a in angles]
        # the two pure torsions about the normal
        return forces + [np.concatenate([nu, [sign * torsion_mu]]) for sign in (1.0, -1.0)]


_LOG4 = float(np.log(4.0))

#: the one object per model
MODELS = {ContactModel.FPC: Frictionless(), ContactModel.PCWF: PointWithFriction(), ContactModel.SFCE: SoftFinger()}


def _parts(Y, nu):
    """Normal part s, tangential part, its length t and unit direction e_t (0 where t = 0) of rows."""
    f = Y[:, :3]
    s = f @ nu
    tangential = f - s[:, None] * nu
    t = np.linalg.norm(tangential, axis=1)
    e_t = np.divide(tangential, t[:, None], out=np.zeros_like(tangential), where=t[:, None] > 0)
    return s, tangential, t, e_t


@functools.lru_cache(maxsize=256)
def groups(models: tuple) -> tuple:
    """The contacts grouped by model, in the order of :class:`ContactModel`: per model present
    ``(behaviour, indices (kg,), columns (kg, size))``, ``columns`` the positions of each member's
    variables in the stacked vector x (read-only arrays)."""
    sizes = [MODELS[ContactModel(m)].size for m in models]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    found = []
    for model in ContactModel:
        members = np.array([i for i, m in enumerate(models) if ContactModel(m) is model], dtype=int)
        if not len(members):
            continue
        columns = offsets[members][:, None] + np.arange(MODELS[model].size)[None, :]
        members.setflags(write=False)
        columns.setflags(write=False)
        found.append((MODELS[model], members, columns))
    return tuple(found)
