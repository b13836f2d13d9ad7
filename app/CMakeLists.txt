# app/: the omnimerge command line; the only place that wires sim or hw to nav.
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
configure_file(version.h.in "${CMAKE_BINARY_DIR}/generated/app/version.h" @ONLY)

file(GLOB app_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cc")
list(FILTER app_sources EXCLUDE REGEX "(_main|_test)\\.cc$")
# An object library keeps every command's static registration in the binary.
add_library(omnimerge_app OBJECT ${app_sources})
target_include_directories(omnimerge_app PUBLIC "${OMNIMERGE_ROOT}" "${CMAKE_BINARY_DIR}/generated")
target_link_libraries(omnimerge_app PUBLIC
  omnimerge::robot omnimerge::config omnimerge::worlds omnimerge::render omnimerge::sim
  omnimerge::hw omnimerge::nav CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json
  ${OpenCV_LIBS})
omnimerge_path_definitions(omnimerge_app)

add_executable(omnimerge omnimerge_main.cc)
target_link_libraries(omnimerge PRIVATE omnimerge_app)
set_target_properties(omnimerge PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

file(GLOB app_fuzzers CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzz.cc")
foreach(f IN LISTS app_fuzzers)
  omnimerge_fuzz_target(LAYER app SOURCE ${f} LIBS omnimerge_app)
endforeach()

file(GLOB app_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc")
if(app_tests)
  omnimerge_tests(NAME app_test SOURCES ${app_tests} LIBS omnimerge_app)
  target_compile_definitions(app_test PRIVATE OMNIMERGE_BIN="$<TARGET_FILE:omnimerge>")
  add_dependencies(app_test omnimerge)
endif()
