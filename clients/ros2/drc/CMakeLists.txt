# The ROS 2 package "drc": the messages of drcd's DDS endpoint under
# drcd --dds-naming ros2. Build it in a colcon workspace (a copy or a symlink
# of this folder under src/); it is not part of drc's own CMake build, which
# compiles the same definitions from api/dds/ros2/drc_ros2.idl.
cmake_minimum_required(VERSION 3.8)
project(drc)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/StateMeasurement.msg"
  "msg/ControlAction.msg"
  "msg/TightenRequest.msg"
  "msg/TightenReply.msg"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
