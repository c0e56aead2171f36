"""The ROS-free core: grids, layers, fusion, MPPI, kinematics. Arrays in, arrays out; no ROS imports."""
