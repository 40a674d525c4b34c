add_executable(tofarm
  main.cc
  #inspect_command.cc
)
target_include_directories(tofarm PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tofarm PRIVATE tofarm::common tofarm::tof CLI11::CLI11)
