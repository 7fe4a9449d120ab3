# The sphere of thesis Table 6.1 (centre (-0.4, 0, 0.7) m, r 0.1 m) as a model, welded to the
# world. Use it as a scenario's scene.directives instead of (or besides) scene.obstacles:
#   scene: {obstacles: [], directives: package://drake_brake_models/scenes/sphere_obstacle.dmd.yaml}
directives:
- add_model:
    name: sphere_obstacle
    file: package://drake_brake_models/scenes/sphere_obstacle.sdf
- add_weld:
    parent: world
    child: sphere_obstacle::sphere
    X_PC:
      translation: [-0.4, 0.0, 0.7]
