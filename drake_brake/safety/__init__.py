"""The safety decision: the trigger (latch and fail-safe) and what it is made of.

- trigger.py: BrakingTrigger, the LeafSystem that decides, every tick, whether to brake;
- margin.py: the noise margin d̂ is lowered by;
- deadline.py: what a tick that missed its deadline does (brake; hold, experimental);
- tick_log.py, audit.py: instrumentation (costs, failures; the reference beside the fast path),
  which never changes a decision.

What d̂ is, and why braking on it is safe, is distance/reference.py's.
"""

from drake_brake.safety.margin import NoiseMargin
from drake_brake.safety.trigger import BrakingTrigger

__all__ = ["BrakingTrigger", "NoiseMargin"]
