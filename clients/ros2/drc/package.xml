<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>drc</name>
  <version>0.1.0</version>
  <description>The messages of drcd's DDS endpoint (drcd --dds-naming ros2): StateMeasurement, ControlAction, TightenRequest, TightenReply on /drc_state, /drc_control, /drc_tighten_request, /drc_tighten_reply.</description>
  <maintainer email="drc@example.invalid">drc</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
