# Scalar type of the control laws (issue 8): the double and the float instantiation of each law
# side by side in closed loop against the tests' simulated plants, with a derived error bound;
# no heap use in the float path; the float and the double step's cost on the host and on the
# Cortex-M targets. One file per seed.
include(seed000.cmake)
include(seed002.cmake)
include(seed003.cmake)
include(seed004.cmake)
