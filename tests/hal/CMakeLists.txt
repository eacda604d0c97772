mc_add_gtest(NAME test_hal_common
  SOURCES test_log_line.cpp test_params.cpp test_can_frame.cpp test_bus_uri.cpp test_candump.cpp
          test_number_text.cpp
  LIBS hal_linux
  LABELS unit hal)
