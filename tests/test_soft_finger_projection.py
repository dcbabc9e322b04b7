"""The soft-finger cone projection (one home: ``cones.project_elliptic``) and the L2 epsilon of
soft fingers, against Moreau's decomposition and an independent Clarabel SOCP.

Regression: the projection used to search its multiplier lam near 1, where ``1 - lam`` loses
every digit when the normal part is tiny against the torsion. Example 4's antipodal soft-finger
grasps then got L2 support values 12 % off and epsilon_l2 values that changed with the grasp's
orientation (0.00123 to 0.00141 for one grasp rotated), with brackets that did not contain the
true value 0.00140719508946.
"""

import clarabel
import numpy as np
import pytest
import scipy.sparse as sparse
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from graspplan import quality
from graspplan.cones import project_elliptic
from graspplan.contacts import ContactModel, ContactSet, grasp_map
from graspplan.quality.epsilon.support_function import Budget, SupportFunction

MU, MT = 0.5, 0.1


def moreau_residuals(z, mu, mt):
    """How far ``p = Proj(z)`` is from Moreau's decomposition ``z = p + q``, p in K, q in the polar
    cone, ``p . q = 0``: (cone violation of p, polar violation of q, |p . q|), each relative to |z|."""
    s, a, b = (float(v) for v in project_elliptic(*z, mu, mt))
    scale = max(np.abs(z).max(), 1e-300)  # compare at unit scale (no squares underflow)
    p = np.array([s, a, b]) / scale
    q = np.asarray(z) / scale - p
    s, a, b = p
    scale = 1.0
    in_cone = max(np.hypot(a / mu, b / mt) - s, 0.0) / scale
    in_polar = max(np.hypot(mu * q[1], mt * q[2]) + q[0], 0.0) / scale
    return in_cone, in_polar, abs(p @ q) / scale / scale


finite = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(finite, st.floats(0, 1e3), finite, st.sampled_from([-40, -16, -8, 0]))
def test_projection_is_moreaus_decomposition(s0, a0, b0, exponent):
    """Including normal parts 1e-8 to 1e-40 of the rest (the regime the old search lost)."""
    z = (s0 * 10.0**exponent, a0 * (10.0**exponent if exponent < -8 else 1.0), b0)
    cone, polar, orthogonal = moreau_residuals(z, MU, MT)
    assert cone <= 1e-12 and polar <= 1e-12 and orthogonal <= 1e-12


def test_pure_torsion_projects_to_the_torsion_cone_edge():
    """s0 = 1e-17, no tangential part: the projection of (s0, b0) onto ``|b| <= mt s`` in closed form."""
    s, a, b = project_elliptic(1e-17, 0.0, 0.01, MU, MT)
    assert float(s) == pytest.approx((1e-17 + MT * 0.01) / (1 + MT**2), rel=1e-14)
    assert float(b) == pytest.approx(MT * float(s), rel=1e-14)
    assert float(a) == 0.0


def antipodal(seed):
    e = Rotation.random(random_state=seed).apply([1.0, 0.0, 0.0])
    return ContactSet(np.array([100 * e, -100 * e]), np.array([e, -e]), (ContactModel.SFCE,) * 2, np.full(2, MU), np.full(2, MT), 100.0)


def socp_support(contacts, d):
    """``max d^T G x  s.t.  x in FC, |x|_2 <= 1`` by Clarabel: an independent route to h_L2(d)."""
    G = grasp_map(contacts)
    c = G.T @ d
    n = G.shape[1]
    nu = -contacts.normals
    blocks = [np.vstack([np.zeros((1, n)), -np.eye(n)])]
    b = [1.0] + [0.0] * n
    cones = [clarabel.SecondOrderConeT(n + 1)]
    for i in range(contacts.count):
        o = 4 * i
        tangent = np.linalg.svd(nu[i][:, None])[0][:, 1:]
        A = np.zeros((4, n))
        A[0, o : o + 3] = -nu[i]
        A[1:3, o : o + 3] = -tangent.T / MU
        A[3, o + 3] = -1.0 / MT
        blocks.append(A)
        b += [0.0] * 4
        cones.append(clarabel.SecondOrderConeT(4))
    options = clarabel.DefaultSettings()
    options.verbose = False
    options.tol_gap_abs = options.tol_gap_rel = options.tol_feas = 1e-12
    solver = clarabel.DefaultSolver(sparse.csc_matrix((n, n)), -c, sparse.csc_matrix(np.vstack(blocks)), np.array(b), cones, options)
    solution = solver.solve()
    assert str(solution.status) in ("Solved", "AlmostSolved")
    return -solution.obj_val


def test_soft_finger_l2_epsilon_does_not_depend_on_the_grasps_orientation():
    epsilon = quality.get("epsilon_l2")
    values = []
    for seed in range(6):
        contacts = antipodal(seed)
        evaluation = epsilon.evaluate(contacts, gradient=False, bounds=True)
        lower, upper = evaluation.details["bounds"]
        direction = np.array(evaluation.details["direction"])
        # the value is the support at the reported worst direction, by an independent SOCP
        assert socp_support(contacts, direction) == pytest.approx(evaluation.value, rel=1e-8)
        assert lower <= evaluation.value <= upper
        values.append(evaluation.value)
    assert np.ptp(values) <= 1e-9 * np.mean(values)
    # sampled directions never go below the certified lower end of the bracket
    contacts = antipodal(3)
    support = SupportFunction(contacts, Budget.L2, compiled=False)
    D = np.random.default_rng(0).normal(size=(4000, 6))
    lower = quality.get("epsilon_l2").evaluate(contacts, gradient=False, bounds=True).details["bounds"][0]
    assert support.values(D / np.linalg.norm(D, axis=1)[:, None]).min() >= lower


@pytest.mark.parametrize("mt", [0.05, 0.1, 0.3])
def test_antipodal_soft_fingers_l2_epsilon_has_its_closed_form(mt):
    """Two antipodal soft fingers at distance R, torque scale L: the worst wrench is a pure torque
    about their axis, resisted by torsion alone; each finger's torsion cone ``|tau| <= mt s``
    takes the projection of a pure torsion ``b0`` to norm ``mt |b0| / sqrt(1 + mt^2)``, so
    ``epsilon_l2 = mt sqrt(2 / (1 + mt^2)) / L`` (paper Example 4's grasp: 0.00140719508946)."""
    e = np.array([0.0, 0.6, 0.8])
    L = 100.0
    contacts = ContactSet(np.array([L * e, -L * e]), np.array([e, -e]), (ContactModel.SFCE,) * 2, np.full(2, MU), np.full(2, mt), L)
    value = quality.get("epsilon_l2").evaluate(contacts, gradient=False).value
    assert value == pytest.approx(mt * np.sqrt(2.0 / (1.0 + mt * mt)) / L, rel=1e-9)
