"""Collision detection and reaction: the layer below the brake (thesis ch. 5.2, Table 5.1)."""
