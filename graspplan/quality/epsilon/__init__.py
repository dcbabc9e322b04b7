"""The epsilon family: the largest wrench ball inside ``K_U = G(FC ∩ U)`` and the functions built on it.

Files by what they hold:

* :mod:`~graspplan.quality.epsilon.functions`: the registered quality functions (``epsilon_l1``,
  ``epsilon_l2``, ``epsilon_linf``, ``max_transfer`` (g1), ``max_normal_force`` (g2),
  ``min_singular_value``) and their gradients;
* :mod:`~graspplan.quality.epsilon.support_function`: the closed-form support functions h_U;
* :mod:`~graspplan.quality.epsilon.worst_direction`: the minimisation ``r = min_{|d|=1} h(d)``
  over directions (the numpy and Clarabel reference path, and the driver of the kernels);
* :mod:`~graspplan.quality.epsilon.kernels`: the compiled (numba) worst-direction kernels;
* :mod:`~graspplan.quality.epsilon.bracket`: the certified bracket (convex-hull lower bound) and
  the pyramid (Ferrari-Canny) baseline;
* :mod:`~graspplan.quality.epsilon.polygon_hull`: the facets of the bracket's inner polytope for
  three point contacts with friction, enumerated without Qhull.

The registry (:mod:`graspplan.quality.base`) imports ``functions`` to register them.
"""

from .functions import EpsilonL1, EpsilonL2, EpsilonLinf, MaxNormalForce, MaxTransfer, MinSingularValue

__all__ = ["EpsilonL1", "EpsilonL2", "EpsilonLinf", "MaxNormalForce", "MaxTransfer", "MinSingularValue"]
