cmake_minimum_required(VERSION 3.16)
project(pmf_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Element.msg"
  "msg/FixedObject.msg"
  "msg/Constraint.msg"
  "msg/Task.msg"
  "msg/FreeParameter.msg"
  "msg/Solution.msg"
  "msg/GuidanceStatus.msg"
  "msg/SequenceStep.msg"
  "msg/Choice.msg"
  "srv/Solve.srv"
  "srv/SetTask.srv"
  "srv/Instance.srv"
  "srv/Project.srv"
  "action/FollowSequence.action"
  DEPENDENCIES geometry_msgs std_msgs action_msgs
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
