# Included after rosidl_generate_interfaces() by this package and by src/vendor/tf2_msgs.
#
# The ROS pip wheels export CMake targets whose include paths point at the build machine's
# interpreter (/opt/python/cp311-cp311/include/python3.11 and its NumPy headers). They do not
# exist here, so CMake refuses to use the targets: swap them for this interpreter's (and
# NumPy's) include directories.
set(_bogus_prefix "/opt/python/cp311-cp311/")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported)
  get_target_property(_includes ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _includes)
    continue()
  endif()
  set(_fixed "")
  set(_changed FALSE)
  foreach(_dir IN LISTS _includes)
    string(FIND "${_dir}" "${_bogus_prefix}" _at)
    if(_at EQUAL 0 AND NOT EXISTS "${_dir}")
      set(_changed TRUE)
    else()
      list(APPEND _fixed "${_dir}")
    endif()
  endforeach()
  if(_changed)
    list(APPEND _fixed ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    list(REMOVE_DUPLICATES _fixed)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
  endif()
endforeach()
