"""The codes the compiled kernels take and return: budgets and statuses (int codes).

A leaf without numba, like :mod:`graspplan.cone_codes`: the kernels' callers read these codes
without importing the kernel modules, so a process that runs the kernels built ahead of time
(:mod:`graspplan.native`) never imports numba. The kernel modules import them from here (and
keep their former names).
"""

from __future__ import annotations

#: the conic solver's statuses (:func:`graspplan.solvers.conic_kernels.conic_solve`), which the
#: L1 / LINF refinement (:func:`graspplan.quality.epsilon.kernels.refine`) returns too
SOLVED, MAX_ITERATIONS, NUMERICAL, ALMOST_SOLVED = 0, 1, 2, 3
#: the L2 kernels' statuses (:mod:`graspplan.quality.epsilon.l2_kernels`)
L2_SOLVED, L2_FAILED = 0, 2
#: budget codes of the L1 / LINF kernels (``Budget`` members in support_function.py)
L1, LINF = 1, 3
#: the sphere cover's statuses (:func:`graspplan.quality.epsilon.cover_kernels.certify`)
CERTIFIED, LOWER, BUDGET, STALLED = 0, 1, 2, 3
#: the facet enumeration's statuses (:func:`graspplan.quality.epsilon.polygon_kernels.enumerate_facets`)
ENUMERATED, FALLBACK = 0, 1
