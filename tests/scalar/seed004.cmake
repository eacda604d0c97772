# Seed 004's quaternion and pose tools in float beside double (bounds derived in the file).
mc_add_gtest(NAME scalar_quaternion_test
  SOURCES quaternion_scalar_test.cpp
  LIBS fw_math Eigen3::Eigen
  LABELS unit math)

# The LWR4+ model (seed 004) in float beside double (bounds derived in the file).
mc_add_gtest(NAME scalar_lwr4_test
  SOURCES lwr4_scalar_test.cpp
  LIBS fw_model_lwr4
  LABELS unit math)
