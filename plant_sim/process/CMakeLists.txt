# plant_process: what the plant processes (arm2-plant, lwr-plant, hexapod-plant) share - the
# lockstep / real-time cycle around plant::DriveNode (NMT, SYNC, latch and sample, late and
# missed commands, watchdog end, heartbeat pacing, the firmware's leaving), the ground-truth and
# statistics files, the command line with its parameter checks, and the signals. The robot's
# mechanics, sensors and columns come in through plant_process::Robot (cycle_loop.hpp).
add_library(plant_process STATIC src/cycle_loop.cpp src/command_line.cpp)
target_include_directories(plant_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(plant_process PUBLIC plant_drives hal_linux PRIVATE mc_warnings)
