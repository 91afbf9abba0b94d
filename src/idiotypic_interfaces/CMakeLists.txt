cmake_minimum_required(VERSION 3.16)
project(idiotypic_interfaces NONE)

# Messages only: C is enough for the generators; C++ is needed by the C++ type supports.
enable_language(C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

set(msg_files
  "msg/Blob.msg"
  "msg/BlobArray.msg"
  "msg/Antigens.msg"
  "msg/ArbiterState.msg"
  "msg/RunStatus.msg"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  DEPENDENCIES std_msgs
)

include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/wheel_includes.cmake)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
