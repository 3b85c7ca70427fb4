<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ascento_sim_bridge</name>
  <version>0.1.0</version>
  <description>MuJoCo simulated Ascento node with the real robot's ROS interfaces.</description>
  <maintainer email="dev@ascento-stack.invalid">ascento-stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- MP4 rendering only (--render x.mp4); the venv uses the imageio-ffmpeg wheel instead -->
  <exec_depend>ffmpeg</exec_depend>
  <exec_depend>ascento_core</exec_depend>
  <exec_depend>ascento_models</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
