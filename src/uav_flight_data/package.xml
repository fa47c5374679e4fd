<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_flight_data</name>
  <version>0.1.0</version>
  <description>Flight data: the flight_recorder node (every topic, /tf built from odometry, into a rosbag2 MCAP bag through rosbags) and uav-analyze (trajectories, outcomes, Section VI rates, separations, SINR and disconnection spells from a bag).</description>
  <maintainer email="team@example.com">UAV Nav Team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>uav_interfaces</exec_depend>
  <exec_depend>uav_msgs_py</exec_depend>
  <exec_depend>uav_sim_world</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- rosbags (pip only, no rosdep key): the bag writer and reader -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
