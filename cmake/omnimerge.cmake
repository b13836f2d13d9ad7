# Build helpers shared by every layer.
#
# omnimerge_layer(NAME <layer> [LIBS <targets>...])
#   One static library per top-level folder, named omnimerge_<layer> with alias
#   omnimerge::<layer>. Sources are every *.cc below the folder except *_test.cc
#   and *_main.cc. Every folder holding *_test.cc files gets one GoogleTest
#   executable (<layer>_<subdir>_test) linked to the layer, registered with CTest.
#   Headers are included as "<layer>/<path>.h" from the project root.
#   Every <layer>/fuzz/<name>_fuzz.cc is a fuzz target (omnimerge_fuzz_target).

set(OMNIMERGE_ROOT "${CMAKE_SOURCE_DIR}")
get_filename_component(OMNIMERGE_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" ABSOLUTE)

function(omnimerge_path_definitions target)
  target_compile_definitions(${target} PRIVATE
    OMNIMERGE_SOURCE_DIR="${OMNIMERGE_ROOT}"
    OMNIMERGE_SHARED_DIR="${OMNIMERGE_SHARED_DIR}"
    OMNIMERGE_BINARY_DIR="${CMAKE_BINARY_DIR}")
endfunction()

# Test executables whose name starts with one of these carry the CTest label
# "san" (the others "unit"): the set `make test SAN=1` builds and runs under ASan + UBSan
# (parsers, codecs, maths; docs/architecture.md says why not all).
set(OMNIMERGE_SAN_PREFIXES robot config nav hw)
set(OMNIMERGE_SAN_TARGETS "" CACHE INTERNAL "test executables run under sanitizers")

# omnimerge_tests(NAME <exe> SOURCES <files> LIBS <targets>)
function(omnimerge_tests)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS" ${ARGN})
  # One label per test: gtest_discover_tests flattens PROPERTIES, so a label
  # list ("unit;san") would be read as extra property names.
  set(label unit)
  foreach(prefix IN LISTS OMNIMERGE_SAN_PREFIXES)
    if(T_NAME MATCHES "^${prefix}_")
      set(label san)
      set(OMNIMERGE_SAN_TARGETS "${OMNIMERGE_SAN_TARGETS};${T_NAME}" CACHE INTERNAL "")
    endif()
  endforeach()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  omnimerge_path_definitions(${T_NAME})
  # Device tests talk to emulator threads over pseudo-terminals with timeouts:
  # they run alone, not beside CPU-heavy tests.
  set(serial FALSE)
  if(T_NAME MATCHES "^hw_")
    set(serial TRUE)
  endif()
  gtest_discover_tests(${T_NAME}
    WORKING_DIRECTORY "${CMAKE_BINARY_DIR}"
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS ${label} TIMEOUT 600 RUN_SERIAL ${serial})
endfunction()

function(omnimerge_layer)
  cmake_parse_arguments(L "" "NAME" "LIBS" ${ARGN})
  set(dir "${CMAKE_CURRENT_SOURCE_DIR}")
  file(GLOB_RECURSE all_cc CONFIGURE_DEPENDS "${dir}/*.cc")
  set(lib_sources "")
  set(test_dirs "")
  foreach(f IN LISTS all_cc)
    if(f MATCHES "_test\\.cc$")
      get_filename_component(d "${f}" DIRECTORY)
      list(APPEND test_dirs "${d}")
    elseif(NOT f MATCHES "_main\\.cc$" AND NOT f MATCHES "/fuzz/")
      list(APPEND lib_sources "${f}")
    endif()
  endforeach()
  set(target omnimerge_${L_NAME})
  if(lib_sources)
    add_library(${target} STATIC ${lib_sources})
    target_include_directories(${target} PUBLIC "${OMNIMERGE_ROOT}")
    target_link_libraries(${target} PUBLIC ${L_LIBS})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE "${OMNIMERGE_ROOT}")
    target_link_libraries(${target} INTERFACE ${L_LIBS})
  endif()
  add_library(omnimerge::${L_NAME} ALIAS ${target})
  list(REMOVE_DUPLICATES test_dirs)
  foreach(d IN LISTS test_dirs)
    file(GLOB tests CONFIGURE_DEPENDS "${d}/*_test.cc")
    file(RELATIVE_PATH rel "${OMNIMERGE_ROOT}" "${d}")
    string(REPLACE "/" "_" exe "${rel}_test")
    omnimerge_tests(NAME ${exe} SOURCES ${tests} LIBS ${target})
  endforeach()
  file(GLOB fuzzers CONFIGURE_DEPENDS "${dir}/fuzz/*_fuzz.cc")
  foreach(f IN LISTS fuzzers)
    omnimerge_fuzz_target(LAYER ${L_NAME} SOURCE ${f} LIBS ${target})
  endforeach()
endfunction()

# omnimerge_fuzz_target(LAYER <layer> SOURCE <dir>/fuzz/<name>_fuzz.cc LIBS <targets>)
#   With OMNIMERGE_FUZZ (`make fuzz`, clang): the libFuzzer executable
#   <layer>_fuzz_<name>. Otherwise: <layer>_fuzz_<name>_replay, the same harness
#   with robot/fuzz/replay_main.cc, registered with CTest to run every file of
#   <dir>/fuzz/corpus/<name>/ (label "san" for the layers in
#   OMNIMERGE_SAN_PREFIXES, so `make test SAN=1` replays them under ASan + UBSan).
function(omnimerge_fuzz_target)
  cmake_parse_arguments(F "" "LAYER;SOURCE" "LIBS" ${ARGN})
  get_filename_component(name "${F_SOURCE}" NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name "${name}")
  get_filename_component(fuzz_dir "${F_SOURCE}" DIRECTORY)
  set(exe ${F_LAYER}_fuzz_${name})
  if(OMNIMERGE_FUZZ)
    add_executable(${exe} ${F_SOURCE})
    target_link_libraries(${exe} PRIVATE ${F_LIBS})
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer,address,undefined)
    set_property(GLOBAL APPEND PROPERTY OMNIMERGE_FUZZ_TARGETS ${exe})
    return()
  endif()
  set(corpus "${fuzz_dir}/corpus/${name}")
  if(NOT IS_DIRECTORY "${corpus}")
    message(FATAL_ERROR "fuzz target ${F_SOURCE} has no corpus folder ${corpus} to replay")
  endif()
  set(exe ${exe}_replay)
  add_executable(${exe} ${F_SOURCE} "${OMNIMERGE_ROOT}/robot/fuzz/replay_main.cc")
  target_link_libraries(${exe} PRIVATE ${F_LIBS})
  # FuzzedDataProvider.h, libFuzzer's header-only input splitter, from
  # clang's resource folder (libclang-rt-14-dev), copied alone so that the
  # rest of that folder (clang's own stddef.h, ...) stays out of GCC's path.
  target_include_directories(${exe} PRIVATE "${CMAKE_BINARY_DIR}/generated/fuzz_include")
  add_test(NAME ${exe} COMMAND ${exe} "${corpus}")
  set(label unit)
  if(F_LAYER IN_LIST OMNIMERGE_SAN_PREFIXES)
    set(label san)
    set(OMNIMERGE_SAN_TARGETS "${OMNIMERGE_SAN_TARGETS};${exe}" CACHE INTERNAL "")
  endif()
  set_tests_properties(${exe} PROPERTIES LABELS ${label} TIMEOUT 600)
endfunction()

# libFuzzer's FuzzedDataProvider.h for the replays (above).
if(NOT OMNIMERGE_FUZZ)
  file(GLOB _fdp_candidates /usr/lib/llvm-*/lib/clang/*/include/fuzzer/FuzzedDataProvider.h)
  list(SORT _fdp_candidates COMPARE NATURAL)  # the newest clang: llvm-15 after llvm-9
  list(LENGTH _fdp_candidates _fdp_count)
  if(_fdp_count EQUAL 0)
    message(FATAL_ERROR "fuzzer/FuzzedDataProvider.h not found under /usr/lib/llvm-*: "
                        "the fuzz replays need it (apt-get install libclang-rt-14-dev, or `make deps`)")
  endif()
  list(GET _fdp_candidates -1 _fdp)
  configure_file("${_fdp}" "${CMAKE_BINARY_DIR}/generated/fuzz_include/fuzzer/FuzzedDataProvider.h" COPYONLY)
endif()
