# Paper Example 5 (Sec. VI-C): three point contacts with friction on a sphere of radius 100 mm,
# simplified min-analytic-centre (Problem 5) from (0, 0), (0, 2.5), (0, 3.3). The flow ends in the
# symmetric grasp: three points 120 degrees apart on a great circle, perimeter 3 sqrt(3) R.
name: example5-symmetric
object:
  sphere: {radius: 100.0}
contacts:
  count: 3
  model: pcwf
  mu: 0.5
quality: simplified_analytic_center
torque_scale: auto
search:
  starts: 8
  seed: 0
  initial: [[0.0, 0.0], [0.0, 2.5], [0.0, 3.3]]
  max_iterations: 500
  tolerance: 1.0e-9
output:
  keep: 3
  history: true
