<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_sim_world</name>
  <version>0.1.0</version>
  <description>Multi-UAV simulation world: the batched core, case generators, metrics and the world-simulator node.</description>
  <maintainer email="team@example.com">UAV Nav Team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>uav_interfaces</exec_depend>
  <exec_depend>uav_msgs_py</exec_depend>
  <exec_depend>uav_cellular_model</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- pip-only runtime deps (no rosdep key; pinned in requirements*.txt): pyrvo, filterpy, rosbags, pymavlink -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
