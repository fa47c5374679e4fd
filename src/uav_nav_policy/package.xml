<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_nav_policy</name>
  <version>0.1.0</version>
  <description>Connectivity-aware multi-UAV navigation policies (ORCA baseline and learned policies).</description>
  <maintainer email="team@example.com">UAV Nav Team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>uav_interfaces</exec_depend>
  <exec_depend>uav_msgs_py</exec_depend>
  <exec_depend>uav_cellular_model</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pip-only runtime deps (no rosdep key; pinned in requirements*.txt): pyrvo, filterpy -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
