add_executable(kinesphere-serve main.cc)
target_link_libraries(kinesphere-serve PRIVATE kinesphere_serve kinesphere_cli
                      CLI11::CLI11)
install(TARGETS kinesphere-serve RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
