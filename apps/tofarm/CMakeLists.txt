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
  predict_visibility.cc
  report_command.cc
  command_line.cc
  progress_line.cc
)
target_include_directories(tofarm PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tofarm PRIVATE tofarm::common tofarm::tof CLI11::CLI11)
target_link_libraries(tofarm PRIVATE tofarm::arm tofarm::calib tofarm::markerless)
target_link_libraries(tofarm PRIVATE tofarm::sim tofarm::studies tofarm::motion)
target_link_libraries(tofarm PRIVATE tofarm::targets tofarm::control tofarm::objects tofarm::session tofarm::report)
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
tofarm_add_command_test(calibrate_command_test tofarm::calib tofarm::control tofarm::report yaml-cpp)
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

# The progress display's formatter and its terminal/log/quiet forms.
tofarm_add_test(tofarm::common progress_line_test)
if(TARGET progress_line_test)
  target_sources(progress_line_test PRIVATE progress_line.cc)
endif()
tofarm_add_command_test(progress_command_test tofarm::common)

# `tofarm report` opened in Debian's headless Chromium (release build only: a browser under
# the sanitizers' tree would only test the browser). It makes its own small simulated run.
if(TOFARM_BUILD_TESTS AND NOT TOFARM_SANITIZE)
  add_test(NAME report_browser_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/report_browser_test.sh $<TARGET_FILE:tofarm>
                   ${CMAKE_BINARY_DIR}/report_browser_test
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(report_browser_test PROPERTIES TIMEOUT 120)
endif()
