"""The ROS orchestration layer: the bring-up (our ``ros2 launch``), the missions it runs, the chaos
run, the lifecycle manager, the node-process launcher and the DDS profile."""
