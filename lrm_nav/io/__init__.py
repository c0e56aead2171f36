"""Edges to the outside world: ROS messages <-> arrays, files, models. Each validates what it reads."""
