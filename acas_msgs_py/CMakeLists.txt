cmake_minimum_required(VERSION 3.15)
project(acas_msgs_py NONE)
enable_language(C CXX)

# In an isolated PEP 517 build the ROS packages live in the build environment, which
# ament only searches when it is on AMENT_PREFIX_PATH: derive it from ament_cmake's location
# (<prefix>/share/ament_cmake/cmake).
# pip runs CMake with the environment's interpreter; its prefix (<prefix>/bin/python) holds
# the ROS wheels' CMake packages even when the environment is not activated.
foreach(_exe IN ITEMS "${Python3_EXECUTABLE}" "${Python_EXECUTABLE}")
  if(_exe)
    get_filename_component(_env_prefix "${_exe}" DIRECTORY)
    get_filename_component(_env_prefix "${_env_prefix}" DIRECTORY)
    list(APPEND CMAKE_PREFIX_PATH "${_env_prefix}")
  endif()
endforeach()
if(DEFINED ENV{VIRTUAL_ENV})
  list(APPEND CMAKE_PREFIX_PATH "$ENV{VIRTUAL_ENV}")
endif()
find_package(ament_cmake QUIET)
if(NOT ament_cmake_FOUND)
  message(FATAL_ERROR "ament_cmake not found: install the ros-jazzy-ament-cmake wheel (or source a ROS 2 Jazzy install)")
endif()
get_filename_component(_acas_ros_prefix "${ament_cmake_DIR}/../../.." ABSOLUTE)
if(NOT "$ENV{AMENT_PREFIX_PATH}" MATCHES "${_acas_ros_prefix}")
  set(ENV{AMENT_PREFIX_PATH} "${_acas_ros_prefix}:$ENV{AMENT_PREFIX_PATH}")
endif()
list(APPEND CMAKE_PREFIX_PATH "${_acas_ros_prefix}")

find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# The PyPI message wheels export targets whose include directories point at the machine
# that built the wheels. Keep only the directories that exist here; a regular ROS install
# is left as it is.
get_directory_property(_acas_imported IMPORTED_TARGETS)
foreach(_target IN LISTS _acas_imported)
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(_dirs)
    set(_kept "")
    foreach(_dir IN LISTS _dirs)
      if(_dir MATCHES "^\\$<" OR EXISTS "${_dir}")
        list(APPEND _kept "${_dir}")
      endif()
    endforeach()
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/AircraftState.msg"
  "msg/AircraftStateArray.msg"
  "msg/TrackStatus.msg"
  "msg/Advisory.msg"
  "msg/IntruderSeparation.msg"
  "msg/EncounterStatus.msg"
  "msg/TrafficReport.msg"
  "msg/TrafficReportArray.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)

if(BUILD_TESTING AND NOT SKBUILD)
  # `colcon test`: the interface constants against the paper's action order
  find_package(ament_cmake_pytest REQUIRED)
  ament_add_pytest_test(test_interface_constants test/test_interface_constants.py TIMEOUT 120)
endif()

ament_package()

if(SKBUILD)
  # ament_python_install_package also writes an .egg-info beside pip's .dist-info; drop it
  # so a single `pip uninstall` removes everything.
  install(CODE "file(GLOB _eggs \"\${CMAKE_INSTALL_PREFIX}/lib/python*/site-packages/${PROJECT_NAME}*.egg-info\")
    if(_eggs)
      file(REMOVE_RECURSE \${_eggs})
    endif()")
endif()
