cmake_minimum_required(VERSION 3.16)
project(simulation_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)

# Installed off LD_LIBRARY_PATH (scripts/bootstrap.sh), the libraries find each other, and the
# Python extensions find them, through their RUNPATH; so a sourced ROS install's own
# simulation_interfaces never picks up one of these libraries.
set(CMAKE_INSTALL_RPATH "\$ORIGIN;\$ORIGIN/../../..")

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Bounds.msg"
  "msg/EntityCategory.msg"
  "msg/EntityFilters.msg"
  "msg/EntityInfo.msg"
  "msg/EntityState.msg"
  "msg/Result.msg"
  "msg/SimulationState.msg"
  "msg/SimulatorFeatures.msg"
  "msg/Spawnable.msg"
  "msg/TagsFilter.msg"
  "srv/DeleteEntity.srv"
  "srv/GetEntities.srv"
  "srv/GetEntitiesStates.srv"
  "srv/GetEntityInfo.srv"
  "srv/GetEntityState.srv"
  "srv/GetSimulationState.srv"
  "srv/GetSimulatorFeatures.srv"
  "srv/GetSpawnables.srv"
  "srv/ResetSimulation.srv"
  "srv/SetEntityState.srv"
  "srv/SetSimulationState.srv"
  "srv/SpawnEntity.srv"
  "srv/StepSimulation.srv"
  "action/SimulateSteps.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs)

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

# The package's __init__.py (the generated one is empty): it loads this build's type support
# libraries by their paths when this build is the one imported, for rosidl's lookup. Copied
# unconditionally over the generated one: install(FILES) skips a file whose time is within a
# second of the one it would replace (CMake's up-to-date test), and the generated file is
# written about a second after bootstrap.sh copies the sources, so it was kept at random.
set(_init_dest "${PYTHON_INSTALL_DIR}/${PROJECT_NAME}/__init__.py")
install(CODE "
  execute_process(COMMAND \"${CMAKE_COMMAND}\" -E copy
                          \"${CMAKE_CURRENT_SOURCE_DIR}/python/__init__.py\"
                          \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${_init_dest}\"
                  RESULT_VARIABLE _copied)
  if(NOT _copied EQUAL 0)
    message(FATAL_ERROR \"could not install simulation_interfaces/__init__.py\")
  endif()
  message(STATUS \"Installing (always): \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${_init_dest}\")
")

ament_export_dependencies(rosidl_default_runtime)
ament_package()
