# bench/: Google Benchmark programs, one per *_bench.cc, linked to every layer.
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc")
foreach(src IN LISTS bench_sources)
  get_filename_component(name "${src}" NAME_WE)
  add_executable(${name} "${src}")
  target_link_libraries(${name} PRIVATE omnimerge::robot omnimerge::config omnimerge::worlds
                        omnimerge::render omnimerge::sim omnimerge::hw omnimerge::nav
                        benchmark::benchmark benchmark::benchmark_main)
  omnimerge_path_definitions(${name})
endforeach()
