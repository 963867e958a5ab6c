add_executable(kinesphere-index main.cc)
target_link_libraries(kinesphere-index PRIVATE kinesphere kinesphere_cli CLI11::CLI11)
install(TARGETS kinesphere-index RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
