# The paper's Example 1 ellipsoid (radii 1, 1, 3) as a triangle mesh (meshes/ellipsoid_1_1_3.stl,
# 20,480 triangles, made by python -m scripts.make_meshes), start from Example 1's start given as points.
name: mesh-ellipsoid
object:
  mesh:
    path: ../meshes/ellipsoid_1_1_3.stl
contacts:
  count: 3
  model: pcwf
  mu: 0.5
quality: simplified_max_transfer
search:
  starts: 8
  seed: 0
  initial: [[1.0, 0.0, 0.0], [0.7071, 0.7071, 0.0], [0.6533, -0.6533, 1.1481]]
  max_iterations: 300
output:
  keep: 3
