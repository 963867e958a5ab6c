# Command-line errors in the programs' own voice (cli_errors.h), for the
# three programs and their tests.
add_library(kinesphere_cli STATIC cli_errors.cc)
target_compile_options(kinesphere_cli PRIVATE -Wall -Wextra)
target_include_directories(kinesphere_cli PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(kinesphere_cli PUBLIC CLI11::CLI11 PRIVATE kinesphere)
