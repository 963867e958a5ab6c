# libFuzzer targets, one per reader (see scripts/fuzz.sh and RESULTS.md).
# Built only with -DKINESPHERE_BUILD_FUZZERS=ON and clang; the top-level
# CMakeLists.txt then compiles the library with the same sanitizers.
foreach(name bvh_fuzzer c3d_fuzzer trc_fuzzer asf_amc_fuzzer)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE kinesphere)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${PROJECT_BINARY_DIR}/fuzz)
endforeach()
