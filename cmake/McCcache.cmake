# ccache as the compiler launcher of every preset (host and Cortex-M), when it is installed.
# The cache stays in ccache's default place (~/.cache/ccache). Its settings travel with the
# launcher, so that tools/test, tools/hil, tools/mcu-run and a plain `cmake --build` all use them:
#   CCACHE_BASEDIR=<source root>  paths below the checkout are hashed relative to the build tree,
#                                 so a clone in another folder hits the same entries
#   CCACHE_NOHASHDIR=1            the compile directory (DW_AT_comp_dir of -g builds) is not
#                                 hashed either
#   CCACHE_MAXSIZE=5G             the cache's size limit
# -DMC_CCACHE=OFF compiles without it; a launcher set on the command line is kept.
option(MC_CCACHE "Compile through ccache when it is installed" ON)
if(MC_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER AND NOT CMAKE_C_COMPILER_LAUNCHER)
  find_program(MC_CCACHE_EXE ccache)
  find_program(MC_ENV_EXE env)
  if(MC_CCACHE_EXE AND MC_ENV_EXE)
    set(_mc_launcher ${MC_ENV_EXE} CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=1
                     CCACHE_MAXSIZE=5G ${MC_CCACHE_EXE})
    set(CMAKE_C_COMPILER_LAUNCHER ${_mc_launcher})
    set(CMAKE_CXX_COMPILER_LAUNCHER ${_mc_launcher})
  endif()
endif()
