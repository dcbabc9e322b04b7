"""Support functions of the wrench bodies ``K_U = G(FC ∩ U)`` in closed form (MATH.md section 4).

For a direction ``d = (a, b)`` in R^6 put ``c = G^T d`` (``c_i`` the block of contact i). Then

    L1    U = {sum of normal forces <= 1}:    h(d) = max_i sigma_i(c_i)
    LINF  U = {each normal force <= 1}:       h(d) = sum_i sigma_i(c_i)
    L2    U = {|x| <= 1}:                     h(d) = |Proj_FC(c)|

with ``sigma_i(c) = max(0, c . nu~ + |B_i c|)`` the support of contact i's unit-normal-force slice
(``nu~`` selects the normal part, ``B_i`` is ``mu T_i^T`` for PCWF and ``diag(mu T_i^T, mu_t)`` for
SFCE, with ``T_i`` an orthonormal tangent basis (3, 2), and empty for FPC). Writing ``raw_i(d) = a_i . d + |M_i d|`` with ``a_i = G_i nu~_i`` and ``M_i = B_i G_i^T`` makes
every quantity a function of d alone, evaluated for many directions at once.

The maximiser of contact i's slice is ``x_i* = nu~_i + B_i^T u_i`` with ``u_i = M_i d / |M_i d|``,
so ``grad raw_i = G_i x_i* = a_i + M_i^T u_i`` and ``Hess raw_i = M_i^T (I - u u^T) M_i / |M_i d|``.
"""

from __future__ import annotations

import enum

import numpy as np

from ...cones import project
from ...contact_models import groups
from ...contacts import ContactSet, grasp_map
from ...vectors import tangent_bases


class Budget(str, enum.Enum):
    """Force budgets U of the epsilon qualities."""

    L1 = "l1"  # sum of normal forces <= 1 (Ferrari-Canny Q_1)
    L2 = "l2"  # Euclidean unit ball of the stacked force vector
    LINF = "linf"  # each normal force <= 1 (Ferrari-Canny Q_inf)


class SupportFunction:
    """``h(d) = max { d^T G x : x in FC ∩ U }`` of one contact set and budget, for batches of d.

    Attributes
    ----------
    contacts : ContactSet
    budget : Budget
    G : (6, n) float
        The grasp map (torques divided by the torque scale).
    a : (k, 6) float
        ``G_i nu~_i``: the wrench of a unit normal force at contact i.
    M : (k, 3, 6) float
        ``B_i G_i^T`` padded with zero rows.
    compiled : bool
        Whether its searches and L2 values may run on the compiled kernels
        (:mod:`graspplan.quality.epsilon.kernels`); False keeps them on the numpy and Clarabel reference
        path, which needs no compiling (see :func:`graspplan.quality.compiling.uses_kernels`).
    """

    def __init__(self, contacts: ContactSet, budget: Budget, compiled: bool = True):
        self.contacts = contacts
        self.budget = Budget(budget)
        self.compiled = bool(compiled)
        # a writable copy: numba compiles a read-only array as another type (a second compile)
        self.G = np.array(grasp_map(contacts))
        k = contacts.count
        offsets = contacts.offsets
        nu = -contacts.normals
        tangents = tangent_bases(nu)  # (k, 3, 2): orthonormal tangent bases, one batched call
        self.a = np.zeros((k, 6))
        self.M = np.zeros((k, 3, 6))
        mu, torsion_mu = contacts.mu, contacts.torsion_mu
        self.normal_parts, self.B = [None] * k, [None] * k  # nu~_i (stacked like x_i) and B_i
        for behaviour, members, _ in groups(contacts.models):
            normal_parts = behaviour.normal_parts(nu[members])
            B = behaviour.dual_norm_maps(tangents[members], mu[members], torsion_mu[members])
            for position, i in enumerate(members):
                self.normal_parts[i], self.B[i] = normal_parts[position], B[position]
            if len(members) == k:
                # one model (every job's): contact i's block of G is blocks[i], the same view as
                # G[:, offsets[i]:offsets[i + 1]], so each batched product is the same BLAS call on
                # the same operands as the loop's below (tests/test_worst_direction_data.py)
                blocks = self.G.reshape(6, k, behaviour.size).transpose(1, 0, 2)
                self.a[:] = np.matmul(blocks, normal_parts[:, :, None])[:, :, 0]
                self.M[:, : B.shape[1]] = np.matmul(B, blocks.transpose(0, 2, 1))
                continue
            for position, i in enumerate(members):
                block = self.G[:, offsets[i] : offsets[i + 1]]
                self.a[i] = block @ normal_parts[position]
                self.M[i, : B.shape[1]] = B[position] @ block.T
        self.cache = {}  # solver templates keyed by purpose (see tangent_plane.tangent_plane_step)
        # the compiled L2 kernels apply where every model has a kernel code (SFCE projections:
        # numpy); l2_kernel_arguments is their leading arguments ``(G, nu, mu, codes, offsets)``
        # (inward normals), or None where they do not apply (another budget, not compiled, SFCE)
        self.l2_kernel_arguments = None
        codes = [model.behaviour.l2_kernel_code for model in contacts.models] if self.compiled and self.budget is Budget.L2 else [None]
        if all(code is not None for code in codes):
            codes = np.array(codes, dtype=np.int64)
            # fresh (writable) copies: numba compiles a kernel once per argument types, and a
            # checked ContactSet's mu is read-only where a flow's trusted one is not, which
            # compiled every L2 kernel twice in a process that saw both (the test suite's did)
            self.l2_kernel_arguments = (
                self.G, np.ascontiguousarray(nu), np.array(contacts.mu, dtype=float), codes, np.array(offsets, dtype=np.int64)
            )

    @property
    def _l2_codes(self):
        """The contacts' compiled L2 projection codes, or None where the kernels do not apply."""
        return None if self.l2_kernel_arguments is None else self.l2_kernel_arguments[3]

    # -- per-contact slice supports ------------------------------------------------------------
    def raw(self, D: np.ndarray):
        """``raw_i(d) = a_i . d + |M_i d|`` for a batch of directions.

        Parameters
        ----------
        D : (m, 6) float

        Returns
        -------
        raw : (m, k) float
        MD : (m, k, 3) float
            ``M_i d``.
        norms : (m, k) float
            ``|M_i d|``.
        """
        MD = np.einsum("kjl,ml->mkj", self.M, D)
        norms = np.sqrt(np.einsum("mkj,mkj->mk", MD, MD))
        return D @ self.a.T + norms, MD, norms

    def slice_forces(self, d: np.ndarray) -> np.ndarray:
        """Per-contact maximisers ``x_i*`` of the unit-normal-force slices at one direction.

        Returns
        -------
        (k, n) float
            Row i holds ``x_i*`` in contact i's block of the stacked force vector (zeros elsewhere).
        """
        raw, MD, norms = self.raw(d[None, :])
        offsets = self.contacts.offsets
        out = np.zeros((self.contacts.count, offsets[-1]))
        for i in range(self.contacts.count):
            x = self.normal_parts[i].copy()
            rows = len(self.B[i])
            if norms[0, i] > 0:
                x += self.B[i].T @ (MD[0, i, :rows] / norms[0, i])
            out[i, offsets[i] : offsets[i + 1]] = x
        return out

    # -- the support function ------------------------------------------------------------------
    def values(self, D: np.ndarray) -> np.ndarray:
        """``h(d)`` for a batch (m, 6) of directions (not necessarily unit: h is 1-homogeneous)."""
        D = np.atleast_2d(D)
        if self.budget is Budget.L2:
            if self.l2_kernel_arguments is not None:
                from ... import native  # numba, where the kernels are not built ahead: only a compiled support function loads it

                return native.kernel("l2_values")(*self.l2_kernel_arguments, np.ascontiguousarray(D, dtype=float))
            return np.linalg.norm(project(self.contacts, D @ self.G), axis=1)
        sigma = np.maximum(self.raw(D)[0], 0.0)
        return sigma.max(axis=1) if self.budget is Budget.L1 else sigma.sum(axis=1)

    def support(self, d: np.ndarray):
        """``(h(d), x*)``: the value and a maximising force vector (n,) at one direction."""
        if self.budget is Budget.L2:
            projected = project(self.contacts, d @ self.G)
            value = float(np.linalg.norm(projected))
            return value, (projected / value if value > 0 else projected)
        raw = self.raw(d[None, :])[0][0]
        forces = self.slice_forces(d)
        if self.budget is Budget.L1:
            i = int(np.argmax(raw))
            if raw[i] <= 0:
                return 0.0, np.zeros(self.G.shape[1])
            return float(raw[i]), forces[i]
        positive = raw > 0
        return float(raw[positive].sum()), forces[positive].sum(axis=0)

    def slice_points(self, D: np.ndarray):
        """Every contact's slice maximiser as a wrench, ``G_i x_i* = a_i + M_i^T u_i``, at each
        direction of D (m, 6): ``(raw (m, k), W (m, k, 6))``, ``raw`` as in :meth:`raw`."""
        raw, MD, norms = self.raw(np.atleast_2d(np.asarray(D, dtype=float)))
        U = np.divide(MD, norms[:, :, None], out=np.zeros_like(MD), where=norms[:, :, None] > 0)
        return raw, self.a[None, :, :] + np.einsum("kjl,mkj->mkl", self.M, U)

    def support_points(self, D: np.ndarray) -> np.ndarray:
        """Points of K_U (wrenches G x with x in FC ∩ U) found in the directions D (m, 6), in one
        batch.

        For L1 every contact's slice maximiser ``G_i x_i* = a_i + M_i^T u_i`` is admissible, so each
        direction gives k points (those of contacts with a positive slice support, direction by
        direction, contacts in order); LINF gives the sum of those of one direction; L2 the
        wrench ``G x`` of ``x = Proj_FC(G^T d) / |Proj_FC(G^T d)|``. Directions with ``h(d) = 0``
        give no point.
        """
        D = np.atleast_2d(np.asarray(D, dtype=float))
        if self.budget is Budget.L2:
            projected = project(self.contacts, D @ self.G)
            norms = np.linalg.norm(projected, axis=1)
            keep = norms > 0
            return (projected[keep] / norms[keep, None]) @ self.G.T
        raw, W = self.slice_points(D)
        positive = raw > 0
        if self.budget is Budget.L1:
            return W[positive]
        return np.einsum("mk,mkl->ml", positive.astype(float), W)[positive.any(axis=1)]
