cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME} "msg/TFMessage.msg" DEPENDENCIES geometry_msgs)

# The PyPI wheels' exported *__rosidl_generator_py targets carry the Python and numpy include
# paths of the machine that built them (/opt/python/...): point them at this interpreter's.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
get_property(imported_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(target IN LISTS imported_targets)
  if(target MATCHES "__rosidl_generator_py$")
    set_property(TARGET ${target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
                 ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
