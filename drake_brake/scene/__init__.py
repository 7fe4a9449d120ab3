"""The scene: obstacle types (one file each, registered in obstacle.py) and the world builder.
How far the robot is from them is drake_brake.distance's."""

from drake_brake.scene.obstacle import (
    OBSTACLE_TYPES,
    Obstacle,
    Scene,
    register_obstacle,
    unregister_obstacle,
)

# Registration order is the YAML default: an untagged obstacle is a !Sphere.
from drake_brake.scene.sphere import Sphere  # isort: skip
from drake_brake.scene.box import Box  # isort: skip
from drake_brake.scene.plane import Plane  # isort: skip
from drake_brake.scene.person import Person  # isort: skip
from drake_brake.scene.world import World, add_world, resolve_directives  # noqa: E402

__all__ = [
    "OBSTACLE_TYPES",
    "Box",
    "Obstacle",
    "Person",
    "Plane",
    "Scene",
    "Sphere",
    "World",
    "add_world",
    "register_obstacle",
    "resolve_directives",
    "unregister_obstacle",
]
