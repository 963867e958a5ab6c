find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/*_test.cc is one test program; its suites are registered with
# ctest one by one. Tests find the project's fixtures and ../shared through
# these definitions (the real data may be absent: tests then skip).
file(GLOB KINESPHERE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_library(kinesphere_test_support STATIC test_support.cc)
target_link_libraries(kinesphere_test_support PUBLIC kinesphere_app kinesphere_synth
                      GTest::gtest)
target_include_directories(kinesphere_test_support PUBLIC ${PROJECT_SOURCE_DIR}/src
                           ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(kinesphere_test_support PUBLIC
  KINESPHERE_FIXTURES_DIR="${PROJECT_SOURCE_DIR}/fixtures"
  KINESPHERE_SHARED_MOCAP_DIR="${PROJECT_SOURCE_DIR}/../shared/mocap"
  KINESPHERE_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
foreach(src IN LISTS KINESPHERE_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE kinesphere_test_support GTest::gtest_main
                        nlohmann_json::nlohmann_json SQLite::SQLite3)
  target_include_directories(${name} PRIVATE ${FLANN_INCLUDE_DIR})
  # The server's tests (server_test, pages_test, serve_*_test, motion_data_test, player_test).
  if(name MATCHES "^(server|pages|serve_.+|motion_data|player)_test$")
    target_link_libraries(${name} PRIVATE kinesphere_serve)
  endif()
  if(name STREQUAL "cli_errors_test")
    target_link_libraries(${name} PRIVATE kinesphere_cli)
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  if(TARGET kinesphere-index AND TARGET kinesphere-query AND TARGET kinesphere-serve)
    add_dependencies(${name} kinesphere-index kinesphere-query kinesphere-serve)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endforeach()

# The layer check (cmake/check_layers.cmake) on the tree, and on a fixture
# with a store file reaching up into search and query: it must refuse that.
add_test(NAME Layers.TheTreeKeepsItsLayers
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
add_test(NAME Layers.AnUpwardIncludeFailsTheBuild
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/fixtures/layers/upward
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(Layers.AnUpwardIncludeFailsTheBuild PROPERTIES
  PASS_REGULAR_EXPRESSION "layer store may not use query.*layer store may not use search")
