cmake_minimum_required(VERSION 3.8)
project(fcctl_msgs)

# The messages of fcctl's stage logs. msg/ holds the same files as fcctl/logs/msg/
# (tests/test_ros2_package.py checks them byte for byte).
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ControllerState.msg"
  "msg/DriveController.msg"
  "msg/DriveRobot.msg"
  "msg/ImpedanceState.msg"
  "msg/InterfaceState.msg"
  "msg/ObjectTracking.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
