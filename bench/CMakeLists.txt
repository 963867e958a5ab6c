find_package(benchmark REQUIRED)

# Every bench/*_bench.cc is one Google Benchmark program (build/bin/<name>).
file(GLOB KINESPHERE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src IN LISTS KINESPHERE_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE kinesphere_app kinesphere_synth
                        benchmark::benchmark)
  if(name STREQUAL "serve_bench" OR name STREQUAL "motion_api_bench")
    # The loopback client of the server's tests (tests/loopback_http.h).
    target_link_libraries(${name} PRIVATE kinesphere_serve)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${FLANN_INCLUDE_DIR})
endforeach()

# Writes synthetic takes (for fixtures/generated and the whole-program
# benchmark's archive).
add_executable(kinesphere-synth synth_main.cc)
target_link_libraries(kinesphere-synth PRIVATE kinesphere_synth CLI11::CLI11)
target_include_directories(kinesphere-synth PRIVATE ${PROJECT_SOURCE_DIR}/src)

# Calibrates the comparison's verdict on the Bandai takes of ../shared/mocap
# (bench/README.md, "compare_calibration").
add_executable(compare_calibration compare_calibration.cc)
target_link_libraries(compare_calibration PRIVATE kinesphere)
