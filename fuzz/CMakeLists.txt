# libFuzzer targets (see scripts/fuzz.sh and RESULTS.md): one per reader,
# the --pose-json parser (through FindPose) and the pose index loader.
# Built only with -DKINESPHERE_BUILD_FUZZERS=ON and clang; the top-level
# CMakeLists.txt then compiles the library with the same sanitizers.
foreach(name bvh_fuzzer c3d_fuzzer trc_fuzzer asf_amc_fuzzer pose_json_fuzzer
             pose_index_fuzzer)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE kinesphere kinesphere_synth
                        PkgConfig::XXHASH)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${PROJECT_BINARY_DIR}/fuzz)
endforeach()

# Seeds for the targets without fixtures of their own.
add_executable(make_seeds make_seeds.cc)
target_link_libraries(make_seeds PRIVATE kinesphere_synth
                      nlohmann_json::nlohmann_json)
target_include_directories(make_seeds PRIVATE ${PROJECT_SOURCE_DIR}/src)
set_target_properties(make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/fuzz)
