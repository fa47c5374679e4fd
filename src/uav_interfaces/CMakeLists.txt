cmake_minimum_required(VERSION 3.16)
project(uav_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# The ROS 2 PyPI wheels' exported Python targets name the Python headers of the machine that
# built them (/opt/python/...): point them at this interpreter's. A no-op on a full ROS
# install, where every path exists.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
foreach(dep std_msgs builtin_interfaces)
  set(py_target ${dep}::${dep}__rosidl_generator_py)
  if(TARGET ${py_target})
    get_target_property(dirs ${py_target} INTERFACE_INCLUDE_DIRECTORIES)
    set(kept ${Python3_INCLUDE_DIRS})
    foreach(dir ${dirs})
      if(EXISTS "${dir}")
        list(APPEND kept "${dir}")
      endif()
    endforeach()
    set_target_properties(${py_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${kept}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SinrMeasurement.msg"
  "msg/UavOutcome.msg"
  "msg/FleetOutcomes.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
