# Paper Example 4 (Sec. VI-C): two soft fingers on a sphere of radius 100 mm, simplified
# min-analytic-centre (Problem 5) from (0, 0), (0, 2.5). The flow ends antipodal.
name: example4-antipodal
object:
  sphere: {radius: 100.0}
contacts:
  count: 2
  model: sfce
  mu: 0.5
  torsion_mu: 0.1
quality: simplified_analytic_center
torque_scale: auto
search:
  starts: 8
  seed: 0
  initial: [[0.0, 0.0], [0.0, 2.5]]
  max_iterations: 500
  tolerance: 1.0e-9
output:
  keep: 3
  history: true
