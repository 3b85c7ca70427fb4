<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ascento_core</name>
  <version>0.1.0</version>
  <description>Pure core of ascento-stack: robot model constants, terrain, observation contract, configuration. No rclpy.</description>
  <maintainer email="dev@ascento-stack.invalid">ascento-stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
