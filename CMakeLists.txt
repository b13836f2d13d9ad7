cmake_minimum_required(VERSION 3.25)
project(omnimerge VERSION 0.1.0 DESCRIPTION "Simulation-first map merging for mobile robots"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(OMNIMERGE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(OMNIMERGE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# Options structs are set with designated initialisers (house style), which
# -Wextra would flag for every field left at its default.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)  # GCC 12 false positives in std::string (PR 105329)
endif()

# libFuzzer targets, <layer>/fuzz/*_fuzz.cc (`make fuzz`; clang only).
option(OMNIMERGE_FUZZ "Build the libFuzzer targets in <layer>/fuzz (needs clang)" OFF)
# Under ASan, Eigen allocates its own aligned blocks (malloc + offset) where
# it otherwise calls malloc directly, but the Debian Ceres library was built
# without ASan and frees Eigen's sparse matrices with plain free: ASan stops at
# the bad free (Ceres's Eigen sparse Cholesky, nav/slam/pose_graph.h). ASan's
# malloc aligns to 16 bytes like glibc's, Eigen's default alignment here, so
# Eigen may call it directly too, as it does in the plain build.
if(OMNIMERGE_SANITIZE OR OMNIMERGE_FUZZ)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

enable_testing()
find_package(GTest REQUIRED)
include(GoogleTest)
include(cmake/omnimerge.cmake)

# Layers, in dependency order (see docs/architecture.md).
add_subdirectory(robot)    # value types + the robot interface; depends on nothing
add_subdirectory(config)   # the one YAML loader (edge of the program)
add_subdirectory(worlds)   # world files, built-in worlds, generator
add_subdirectory(render)   # EGL, catadioptric mirror, panoramas
add_subdirectory(sim)      # physics and simulated devices
add_subdirectory(hw)       # real drivers
add_subdirectory(nav)      # SLAM, place recognition, merging: links robot only
add_subdirectory(app)      # the omnimerge command line
add_subdirectory(bench)    # Google Benchmark programs
add_subdirectory(tests)    # cross-layer tests

# `make test SAN=1` builds only the test executables labelled "san".
list(REMOVE_DUPLICATES OMNIMERGE_SAN_TARGETS)
list(REMOVE_ITEM OMNIMERGE_SAN_TARGETS "")
add_custom_target(san_tests DEPENDS ${OMNIMERGE_SAN_TARGETS})
if(OMNIMERGE_FUZZ)
  get_property(fuzz_targets GLOBAL PROPERTY OMNIMERGE_FUZZ_TARGETS)
  add_custom_target(fuzz_targets DEPENDS ${fuzz_targets})
endif()
