"""The distance layer: how far the robot's predicted braking path stays from the obstacles.

reference.py defines d̂'s bound (every row, every pair, the motion bound between rows) and states
its guarantee; bound.py is the fast path held to it. The parts, one concept each:

- shapes.py: per shape, how coal builds it, its bounding radius and axis segment;
- pairs.py: which robot–obstacle pairs, and which engine (SceneGraph, coal) measures each;
- poses.py, robot_poses.py: every pair's geometry posed for one configuration and time;
- segments.py: the pairs' axis-segment lower bounds;
- clearance.py: one configuration's distance (every pair, or culled by the lower bounds);
- lever_arms.py, travel.py: the motion bound between rows;
- rows.py: where the obstacles are for each row (fixed, known, bounded);
- anchors.py, walk.py: measurements of earlier ticks, and the sparse walk over the rows.
"""

from drake_brake.distance.bound import BoundResult, DistanceBound
from drake_brake.distance.clearance import Clearance
from drake_brake.distance.pairs import GeometryPair
from drake_brake.distance.reference import reference_bound
from drake_brake.distance.rows import RowTiming

__all__ = [
    "BoundResult",
    "Clearance",
    "DistanceBound",
    "GeometryPair",
    "RowTiming",
    "reference_bound",
]
