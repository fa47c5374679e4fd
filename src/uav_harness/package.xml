<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_harness</name>
  <version>0.1.0</version>
  <description>Evaluation and training harness above the simulator and the navigator: uav-eval, uav-train, the coverage-aware planner and oracle, model cards, trajectory plots.</description>
  <maintainer email="team@example.com">UAV Nav Team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>uav_msgs_py</exec_depend>
  <exec_depend>uav_cellular_model</exec_depend>
  <exec_depend>uav_sim_world</exec_depend>
  <exec_depend>uav_nav_policy</exec_depend>
  <exec_depend>uav_flight_data</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-torch</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
