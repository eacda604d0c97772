cmake_minimum_required(VERSION 3.25)
project(motion_core VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MC_WERROR "Treat warnings as errors" OFF)
option(MC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MC_BUILD_TESTS "Build the test suites (host only)" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(McCcache)
include(McWarnings)
include(McSanitizers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# The firmware core is built for every target (host and Cortex-M); everything that needs an
# operating system is built for the host only.
add_subdirectory(hal)
add_subdirectory(firmware)

if(NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(plant_sim)
  add_subdirectory(tools)
  if(MC_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
endif()
