# Paper Example 3 (Sec. V-C): three point contacts with friction on the ellipsoid a = b = 1, c = 3,
# min-analytic-centre g3 (Problem 3 with the linear term xi^T x) from the paper's start
# (-0.2684, -0.0820), (-0.2097, 1.4009), (0.7099, -1.3849), A = I (torque_scale 1.0).
# The paper does not state mu; with mu = 0.5 that start is not force closure (fc_margin = -0.27),
# so the run first follows the fc_margin flow into force closure (phase one), then g3's flow.
# One start keeps the run to the paper's own experiment.
name: example3-min-analytic-center
object:
  ellipsoid: {radii: [1.0, 1.0, 3.0]}
contacts:
  count: 3
  model: pcwf
  mu: 0.5
quality: min_analytic_center
torque_scale: 1.0
search:
  starts: 1
  seed: 0
  initial: [[-0.2684, -0.0820], [-0.2097, 1.4009], [0.7099, -1.3849]]
  max_iterations: 500
  tolerance: 1.0e-9
output:
  keep: 1
  history: true
