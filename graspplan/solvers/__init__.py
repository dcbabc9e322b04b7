"""Conic solvers: the one Clarabel adapter and the compiled (numba) interior-point kernels.

Both solve the same conic form (:mod:`graspplan.solvers.conic_form`). The package imports
nothing on import: :mod:`~graspplan.solvers.clarabel_adapter` imports Clarabel when it solves,
and :mod:`~graspplan.solvers.conic_kernels` (numba) is imported only by the code that runs it.
"""
