<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_mavlink_bridge</name>
  <version>0.1.0</version>
  <description>MAVLink autopilot bridge (PX4, ArduPilot) in place of the simulator for one UAV: odometry in ENU/FLU, velocity set-points with clamp, geofence and timeouts; a MAVLink vehicle emulator; PX4 uXRCE-DDS conversions.</description>
  <maintainer email="team@example.com">UAV Nav Team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>uav_msgs_py</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <!-- pip-only runtime dep (no rosdep key; pinned in requirements*.txt): pymavlink -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
