# Build helpers shared by every layer.
#
# omnimerge_layer(NAME <layer> [LIBS <targets>...])
#   One static library per top-level folder, named omnimerge_<layer> with alias
#   omnimerge::<layer>. Sources are every *.cc below the folder except *_test.cc
#   and *_main.cc. Every folder holding *_test.cc files gets one GoogleTest
#   executable (<layer>_<subdir>_test) linked to the layer, registered with CTest.
#   Headers are included as "<layer>/<path>.h" from the project root.
#   With OMNIMERGE_FUZZ, every <layer>/fuzz/<name>_fuzz.cc is a libFuzzer
#   executable <layer>_fuzz_<name> linked to the layer (`make fuzz`, clang).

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
  if(OMNIMERGE_FUZZ)
    file(GLOB fuzzers CONFIGURE_DEPENDS "${dir}/fuzz/*_fuzz.cc")
    foreach(f IN LISTS fuzzers)
      get_filename_component(name "${f}" NAME_WE)
      string(REGEX REPLACE "_fuzz$" "" name "${name}")
      set(exe ${L_NAME}_fuzz_${name})
      add_executable(${exe} ${f})
      target_link_libraries(${exe} PRIVATE ${target})
      target_compile_options(${exe} PRIVATE -fsanitize=fuzzer,address,undefined)
      target_link_options(${exe} PRIVATE -fsanitize=fuzzer,address,undefined)
      set_property(GLOBAL APPEND PROPERTY OMNIMERGE_FUZZ_TARGETS ${exe})
    endforeach()
  endif()
endfunction()
