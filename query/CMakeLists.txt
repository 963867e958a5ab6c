add_executable(kinesphere-query main.cc)
target_link_libraries(kinesphere-query PRIVATE kinesphere_app kinesphere_cli
                      CLI11::CLI11)
install(TARGETS kinesphere-query RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
