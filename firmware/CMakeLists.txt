# The firmware core: OS-free, heap-free C++20 (fixed-size Eigen only, hal/include only).
add_subdirectory(math)
add_subdirectory(protocol)
add_subdirectory(control/virtual_constraint)
add_subdirectory(trajectory/phri_tasks)
add_subdirectory(models/lwr4)
add_subdirectory(runtime)
add_subdirectory(models)
add_subdirectory(trajectory)
add_subdirectory(trajectory/contour)
add_subdirectory(control)
add_subdirectory(control/contour)
add_subdirectory(apps)

# Every other second-level directory (build configuration only: nothing here reaches the
# firmware code) with a CMakeLists.txt (for example control/<law>/,
# models/<robot>/, trajectory/<kind>/), found by itself, so that adding one needs no edit here.
# apps/ adds its own subdirectories.
set(_mc_fw_added math protocol control/virtual_constraint trajectory/phri_tasks models/lwr4
    runtime models trajectory trajectory/contour control control/contour apps)
file(GLOB _mc_fw_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*)
list(SORT _mc_fw_dirs)
foreach(dir ${_mc_fw_dirs})
  file(RELATIVE_PATH _rel ${CMAKE_CURRENT_SOURCE_DIR} ${dir})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT _rel MATCHES "^apps/")
    list(FIND _mc_fw_added ${_rel} _i)
    if(_i EQUAL -1)
      add_subdirectory(${dir})
    endif()
  endif()
endforeach()
