"""Robot-level verification: the per-joint error systems of the uncertain, coupled robot (docs/robot_level.md)."""
