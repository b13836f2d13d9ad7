# hw/: real drivers (Hokuyo SCIP 2.0, Pioneer P2OS, camera) and device emulators.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Threads REQUIRED)
omnimerge_layer(NAME hw LIBS omnimerge::robot omnimerge::config ${OpenCV_LIBS} Threads::Threads util)

# libFuzzer targets for the SCIP and P2OS parsers (`make fuzz`; clang only).
option(OMNIMERGE_FUZZ "Build the libFuzzer targets in hw/fuzz (needs clang)" OFF)
if(OMNIMERGE_FUZZ)
  foreach(name scip p2os)
    add_executable(hw_fuzz_${name} fuzz/${name}_fuzz.cc)
    target_link_libraries(hw_fuzz_${name} PRIVATE omnimerge::hw)
    target_compile_options(hw_fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(hw_fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
endif()
