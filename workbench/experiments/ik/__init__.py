"""Inverse-kinematics experiments on any serial chain (:mod:`.runs`) and their metrics (:mod:`.metrics`)."""
