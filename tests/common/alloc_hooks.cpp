// The allocation counters and replacements of alloc_hooks.hpp, as the object library
// mc_test_alloc_hooks.
#define MC_TEST_ALLOC_HOOKS_IMPLEMENTATION
#include "alloc_hooks.hpp"
