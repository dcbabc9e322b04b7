# Paper Example 2 (Sec. V-B): three point contacts with friction on the ellipsoid a = b = 1, c = 3,
# max-normal-force g2 (Problem 2) = 1 / epsilon_l1, the worst-case least total normal force, from the
# paper's start (0, 0), (0, pi/4), (pi/8, -pi/4), A = I (torque_scale 1.0).
# The paper does not state mu. Its start has all three normals on the x > 0 side, and is force closure
# only for mu >~ 1.49 (fc_margin -0.90 at mu = 0.5, -0.22 at 1.0, +0.0015 at 1.5): graspplan uses mu = 1.5,
# the smallest round value for which the paper's start is force closure, so the flow starts where the
# paper's does (no phase one).
# One start keeps the run to the paper's own experiment.
name: example2-max-normal-force
object:
  ellipsoid: {radii: [1.0, 1.0, 3.0]}
contacts:
  count: 3
  model: pcwf
  mu: 1.5
quality: max_normal_force
torque_scale: 1.0
search:
  starts: 1
  seed: 0
  initial: [[0.0, 0.0], [0.0, 0.7853981633974483], [0.39269908169744826, -0.7853981633974483]]
  max_iterations: 500
  tolerance: 1.0e-9
output:
  keep: 1
  history: true
