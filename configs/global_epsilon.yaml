# The certified global optimum of the Ferrari-Canny epsilon (docs/global.md): two soft fingers on
# the unit sphere, epsilon_l1 (the inradius of the wrench set with the budget "sum of normal
# forces <= 1", maximised). The branch and bound proves that no grasp is better than the antipodal
# one (epsilon_l1 = 0.1, the torsional friction mu_t times the unit torque scale) by more than the
# gap; the lower bound is the certified bracket of the best grasp, the upper the boxes' interval
# bounds. It finishes in a few seconds.
name: global-epsilon
object:
  sphere: {radius: 1.0}
contacts:
  count: 2
  model: sfce
  mu: 0.5
  torsion_mu: 0.1
quality: epsilon_l1
torque_scale: auto
search:
  method: global
  gap: 1.0e-3
  time_limit: 60
  starts: 2
  seed: 0
output:
  keep: 2
