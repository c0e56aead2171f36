<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lrm_nav</name>
  <version>0.1.0</version>
  <description>
    Layered risk mapping and risk-aware MPPI navigation for an autonomous powered
    wheelchair (Quickie Q500M) in expeditionary field hospitals: slope, semantic
    terrain, static and dynamic hazard layers fused by Noisy-OR.
  </description>
  <maintainer email="lrm-nav@example.org">lrm_nav team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <!-- tf2 and Nav2's NavigateToPose: ros-jazzy-tf2-msgs and ros-jazzy-nav2-msgs on a ROS install; the pip
       route builds them from interfaces/ (scripts/build_interfaces). -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>nav2_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- For the launch file's rviz:=true only. -->
  <exec_depend>rviz2</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-rasterio</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <!-- The dispatch console (lrm_console). -->
  <exec_depend>python3-fastapi</exec_depend>
  <exec_depend>python3-uvicorn</exec_depend>
  <exec_depend>python3-websockets</exec_depend>
  <!-- transformers, pymunk, rosbags, onnxruntime, ray, small_gicp and evo have no rosdep key on every platform: pip, see README.md -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
