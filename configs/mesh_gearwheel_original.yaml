# The gear wheel exactly as shipped by the npm package stl-models (MIT; 2,444 triangles, closed),
# kept unsmoothed here to show the raw mesh: the normal field is the plain interpolation of its
# vertex normals (tilted across the flat faces). Default smoothing also loads it now (Taubin with
# on_fold: back_off holds the smoothing back at the 615 folding CAD slivers); prefer
# configs/mesh_gearwheel.yaml, the remeshed gear. Units: mm. See docs/meshes.md.
name: mesh-gearwheel-original
units: {length: mm}
object:
  mesh:
    path: ../meshes/gearwheel.stl
    smoothing: {method: none}     # drop this line for the default (Taubin, backed off at folds)
contacts:
  count: 3
  model: pcwf
  mu: 0.5
quality: simplified_analytic_center
search:
  starts: 8
  seed: 0
  max_iterations: 200
output:
  keep: 3
