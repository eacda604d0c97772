# Helpers shared by several test suites.
#
# mc_test_alloc_hooks: counting replacements of operator new/delete and malloc/calloc/realloc
# (alloc_hooks.hpp). An object library, so that the replacements are always linked in.
add_library(mc_test_alloc_hooks OBJECT alloc_hooks.cpp)
target_include_directories(mc_test_alloc_hooks PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mc_test_alloc_hooks PRIVATE mc_warnings)

# mc_test_common: header-only helpers (law_io.hpp: a control law's inputs and outputs outside the
# executive).
add_library(mc_test_common INTERFACE)
target_include_directories(mc_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mc_test_common INTERFACE fw_runtime)
