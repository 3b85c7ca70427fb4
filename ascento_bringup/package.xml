<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ascento_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the Ascento stack: starts and supervises sim or CAN driver, policy, teleop and recorder; the full-stack demo.</description>
  <maintainer email="dev@ascento-stack.invalid">ascento-stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>ascento_core</exec_depend>
  <exec_depend>ascento_models</exec_depend>
  <exec_depend>ascento_sim_bridge</exec_depend>
  <exec_depend>ascento_policy</exec_depend>
  <exec_depend>ascento_teleop</exec_depend>
  <exec_depend>ascento_can</exec_depend>
  <exec_depend>ascento_record</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
