# The hexapod plant (seed 003): its own mechanics library (nothing from firmware/models or
# firmware/control) and the plant process hexapod-plant. See GEOMETRY.md.
add_library(hexapod_mechanics STATIC src/mechanics.cpp)
target_include_directories(hexapod_mechanics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hexapod_mechanics PUBLIC Eigen3::Eigen PRIVATE mc_warnings)
# Optimised in every build type: unoptimised Eigen makes one RK4 step about 100 times slower,
# which would keep the plant process and its unit tests far from real time in the debug and
# sanitizer builds (the sanitizers instrument optimised code as well).
set(_hexapod_opt $<$<CONFIG:Debug>:-O2>)
target_compile_options(hexapod_mechanics PRIVATE ${_hexapod_opt})

# hexapod-plant: the six drives and the mechanics as one process on the bus.
add_executable(hexapod-plant src/plant_main.cpp src/plant.cpp)
target_link_libraries(hexapod-plant PRIVATE plant_process hexapod_mechanics plant_drives hal_linux
                      mc_warnings)
target_compile_options(hexapod-plant PRIVATE ${_hexapod_opt})
