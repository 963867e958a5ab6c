cmake_minimum_required(VERSION 3.18)
project(kinesphere VERSION 0.1.0 LANGUAGES CXX)

option(KINESPHERE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(KINESPHERE_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(KINESPHERE_BUILD_PROGRAMS "Build kinesphere-index and kinesphere-query" ON)
# libFuzzer targets in fuzz/ (clang only); everything is then compiled with
# AddressSanitizer and UndefinedBehaviorSanitizer. Use its own build folder,
# e.g. scripts/fuzz.sh's build-fuzz.
option(KINESPHERE_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(KINESPHERE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "KINESPHERE_BUILD_FUZZERS needs clang "
                        "(-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  set(KINESPHERE_SANITIZERS
      -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
      -fno-omit-frame-pointer -g)
  add_compile_options(${KINESPHERE_SANITIZERS})
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Qhull CONFIG REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
find_path(FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
# libmicrohttpd (Debian's libmicrohttpd-dev) for kinesphere-serve: an epoll
# loop that holds idle and slow connections without a thread each, with
# per-connection timeouts, a per-client limit and a bounded request head.
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)

# The SQL schema, compiled into the library (schema/NNN_*.sql, applied in
# order; PRAGMA user_version = the number of the last one applied).
file(GLOB KINESPHERE_SCHEMA_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/schema/*.sql)
list(SORT KINESPHERE_SCHEMA_FILES)
set(KINESPHERE_SCHEMA_CC ${PROJECT_BINARY_DIR}/generated/schema_sql.cc)
# The file list goes to the script joined by '|': a ';' would reach the shell.
string(REPLACE ";" "|" KINESPHERE_SCHEMA_FILE_LIST "${KINESPHERE_SCHEMA_FILES}")
add_custom_command(
  OUTPUT ${KINESPHERE_SCHEMA_CC}
  COMMAND ${CMAKE_COMMAND} -DOUT=${KINESPHERE_SCHEMA_CC}
          "-DFILES=${KINESPHERE_SCHEMA_FILE_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_schema.cmake
  DEPENDS ${KINESPHERE_SCHEMA_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_schema.cmake
  COMMENT "Embedding schema/*.sql"
  VERBATIM)

# The layers of src/ (cmake/check_layers.cmake, DESIGN.md): checked before
# anything is compiled, so that an include from a lower layer to a higher
# one fails the build.
add_custom_target(kinesphere_layers ALL
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking the layers of src/ and include/"
  VERBATIM)

# The library (installed, exported as kinesphere::kinesphere): reading
# motion files, the volume curve and key-frames, pose descriptors, the
# catalog, takes, ingest, search and comparison. Not in it: the programs'
# presentation (src/query, src/render: kinesphere_app), the web server
# (src/serve: kinesphere_serve) and the synthetic takes of the tests and
# benches (src/synth: kinesphere_synth).
file(GLOB_RECURSE KINESPHERE_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/*.cc)
list(FILTER KINESPHERE_SOURCES EXCLUDE REGEX "/src/(serve|query|render|synth)/")
add_library(kinesphere STATIC ${KINESPHERE_SOURCES} ${KINESPHERE_SCHEMA_CC})
add_library(kinesphere::kinesphere ALIAS kinesphere)
add_dependencies(kinesphere kinesphere_layers)
target_compile_features(kinesphere PUBLIC cxx_std_17)
target_compile_options(kinesphere PRIVATE -Wall -Wextra)
# Version() (include/kinesphere/version.h) and the programs' --version.
target_compile_definitions(kinesphere PRIVATE
  KINESPHERE_VERSION="${PROJECT_VERSION}")
target_include_directories(kinesphere
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src ${FLANN_INCLUDE_DIR})
target_link_libraries(kinesphere
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json Qhull::qhullcpp
          Qhull::qhull_r PkgConfig::LZ4 PkgConfig::XXHASH Threads::Threads)
set_target_properties(kinesphere PROPERTIES EXPORT_NAME kinesphere)

# The programs' presentation: kinesphere-query's commands (query.h) and the
# pictures (summary_svg.h, compare_svg.h). Not installed.
file(GLOB KINESPHERE_APP_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/query/*.cc ${PROJECT_SOURCE_DIR}/src/render/*.cc)
add_library(kinesphere_app STATIC ${KINESPHERE_APP_SOURCES})
target_compile_options(kinesphere_app PRIVATE -Wall -Wextra)
target_include_directories(kinesphere_app PRIVATE ${PROJECT_SOURCE_DIR}/src
                           ${FLANN_INCLUDE_DIR})
target_link_libraries(kinesphere_app PUBLIC kinesphere
                      PRIVATE nlohmann_json::nlohmann_json)

# The web server: only it links libmicrohttpd. Not installed.
file(GLOB KINESPHERE_SERVE_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/serve/*.cc)
# Its scripts, compiled in (src/serve/static/*, served under /static/).
file(GLOB KINESPHERE_STATIC_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/serve/static/*)
list(SORT KINESPHERE_STATIC_FILES)
set(KINESPHERE_STATIC_CC ${PROJECT_BINARY_DIR}/generated/static_files.cc)
string(REPLACE ";" "|" KINESPHERE_STATIC_FILE_LIST "${KINESPHERE_STATIC_FILES}")
add_custom_command(
  OUTPUT ${KINESPHERE_STATIC_CC}
  COMMAND ${CMAKE_COMMAND} -DOUT=${KINESPHERE_STATIC_CC}
          "-DFILES=${KINESPHERE_STATIC_FILE_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_static.cmake
  DEPENDS ${KINESPHERE_STATIC_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_static.cmake
  COMMENT "Embedding src/serve/static/*"
  VERBATIM)
add_library(kinesphere_serve STATIC ${KINESPHERE_SERVE_SOURCES}
            ${KINESPHERE_STATIC_CC})
target_compile_options(kinesphere_serve PRIVATE -Wall -Wextra)
target_include_directories(kinesphere_serve PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(kinesphere_serve PUBLIC kinesphere_app
                      PRIVATE PkgConfig::MHD Threads::Threads
                              nlohmann_json::nlohmann_json)

# Synthetic takes with known volume extrema, for the tests, the benches and
# the fuzzers' seeds (and fixtures/generated). Not installed.
file(GLOB KINESPHERE_SYNTH_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/synth/*.cc)
add_library(kinesphere_synth STATIC ${KINESPHERE_SYNTH_SOURCES})
target_compile_options(kinesphere_synth PRIVATE -Wall -Wextra)
target_include_directories(kinesphere_synth PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(kinesphere_synth PUBLIC kinesphere)

# The programs' command-line errors (cli/cli_errors.h); its test needs it too.
add_subdirectory(cli)

if(KINESPHERE_BUILD_PROGRAMS)
  add_subdirectory(indexer)
  add_subdirectory(query)
  add_subdirectory(serve)
endif()

if(KINESPHERE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(KINESPHERE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(KINESPHERE_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

install(TARGETS kinesphere EXPORT kinesphereTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The library's API, and nothing else: the programs' headers stay behind.
install(DIRECTORY include/kinesphere DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "query.h" EXCLUDE PATTERN "summary_svg.h" EXCLUDE
        PATTERN "compare_svg.h" EXCLUDE PATTERN "serve.h" EXCLUDE)
install(EXPORT kinesphereTargets NAMESPACE kinesphere::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/kinesphere)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/kinesphereConfig.cmake.in
  ${PROJECT_BINARY_DIR}/kinesphereConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/kinesphere)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/kinesphereConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/kinesphereConfig.cmake
              ${PROJECT_BINARY_DIR}/kinesphereConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/kinesphere)
