add_executable(tofarm
  main.cc
  cli_rules.cc
  ik_command.cc
  fk_command.cc
  simulate_command.cc
  inspect_command.cc
  targets_command.cc
  precision_command.cc
  calibrate_command.cc
  evaluate_command.cc
  arm_source.cc
  goto_command.cc
  move_command.cc
  rig.cc
  stop_signal.cc
  camera_source.cc
  ssc32_emulator_command.cc
  object_report.cc
  background_command.cc
  find_object_command.cc
  pick_command.cc
)
target_include_directories(tofarm PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tofarm PRIVATE tofarm::common tofarm::tof CLI11::CLI11)
target_link_libraries(tofarm PRIVATE tofarm::arm tofarm::calib)
target_link_libraries(tofarm PRIVATE tofarm::sim tofarm::studies tofarm::motion)
target_link_libraries(tofarm PRIVATE tofarm::targets tofarm::control tofarm::objects tofarm::session)
install(TARGETS tofarm RUNTIME DESTINATION bin)

# A test in test/<name>.cc that runs the built tofarm program (its path in TOFARM_BINARY).
function(tofarm_add_command_test name lib)
  tofarm_add_test(${lib} ${name} ${ARGN})
  if(TARGET ${name})
    target_compile_definitions(${name} PRIVATE TOFARM_BINARY="$<TARGET_FILE:tofarm>")
    add_dependencies(${name} tofarm)
  endif()
endfunction()

tofarm_add_command_test(kinematics_command_test tofarm::arm tofarm::calib yaml-cpp)
tofarm_add_command_test(inspect_command_test tofarm::tof yaml-cpp)
tofarm_add_command_test(simulate_command_test tofarm::sim yaml-cpp)
tofarm_add_command_test(targets_command_test tofarm::calib tofarm::sim yaml-cpp)
tofarm_add_command_test(calibrate_command_test tofarm::calib tofarm::control yaml-cpp)
if(TARGET calibrate_command_test)
  # `calibrate --camera sr4000:...` against the fake libmesasr of tofarm/tof/test.
  target_compile_definitions(calibrate_command_test PRIVATE FAKE_MESASR_PATH="$<TARGET_FILE:fake_mesasr>")
  add_dependencies(calibrate_command_test fake_mesasr)
endif()
tofarm_add_command_test(precision_command_test tofarm::common yaml-cpp)
tofarm_add_command_test(motion_command_test tofarm::calib tofarm::sim tofarm::control yaml-cpp)
if(TARGET motion_command_test)
  # goto/pick --camera sr4000:... --record against the fake libmesasr.
  target_compile_definitions(motion_command_test PRIVATE FAKE_MESASR_PATH="$<TARGET_FILE:fake_mesasr>")
  add_dependencies(motion_command_test fake_mesasr)
endif()
tofarm_add_command_test(objects_command_test tofarm::calib tofarm::sim yaml-cpp)
tofarm_add_command_test(hostile_input_test tofarm::common)
