add_executable(tofarm
  main.cc
  ik_command.cc
  fk_command.cc
  simulate_command.cc
  inspect_command.cc
  targets_command.cc
  precision_command.cc
  calibrate_command.cc
  evaluate_command.cc
  sim_calibration.cc
)
target_include_directories(tofarm PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tofarm PRIVATE tofarm::common tofarm::tof CLI11::CLI11)
target_link_libraries(tofarm PRIVATE tofarm::arm tofarm::calib)
target_link_libraries(tofarm PRIVATE tofarm::sim)
target_link_libraries(tofarm PRIVATE tofarm::targets)

tofarm_add_test(tofarm::arm kinematics_command_test tofarm::calib yaml-cpp)
if(TARGET kinematics_command_test)
  target_compile_definitions(kinematics_command_test PRIVATE TOFARM_BINARY="$<TARGET_FILE:tofarm>")
  add_dependencies(kinematics_command_test tofarm)
endif()

tofarm_add_test(tofarm::tof inspect_command_test yaml-cpp)
if(TARGET inspect_command_test)
  target_compile_definitions(inspect_command_test PRIVATE TOFARM_BINARY="$<TARGET_FILE:tofarm>")
  add_dependencies(inspect_command_test tofarm)
endif()

tofarm_add_test(tofarm::sim simulate_command_test yaml-cpp)
if(TARGET simulate_command_test)
  target_compile_definitions(simulate_command_test PRIVATE TOFARM_BINARY="$<TARGET_FILE:tofarm>")
  add_dependencies(simulate_command_test tofarm)
endif()
