# Short programs a C++ user copies: calibrate a rig through the library API, then move the
# arm to a point in camera coordinates through the joint commander. Both run in the tests.
add_executable(calibrate_simulated_rig calibrate_simulated_rig.cc)
target_link_libraries(calibrate_simulated_rig PRIVATE tofarm::calib tofarm::sim)
add_executable(move_to_camera_point move_to_camera_point.cc)
target_link_libraries(move_to_camera_point PRIVATE tofarm::calib tofarm::sim tofarm::control)
set_target_properties(calibrate_simulated_rig move_to_camera_point PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)

if(TOFARM_BUILD_TESTS)
  set(example_cal ${CMAKE_BINARY_DIR}/examples/example_calibration.yaml)
  add_test(NAME example_calibrate_simulated_rig
           COMMAND calibrate_simulated_rig ${example_cal})
  set_tests_properties(example_calibrate_simulated_rig PROPERTIES
    FIXTURES_SETUP example_calibration PASS_REGULAR_EXPRESSION "wrote ")
  add_test(NAME example_move_to_camera_point COMMAND move_to_camera_point ${example_cal})
  # The landed error is printed; with 4 µs deadband and 0.3° backlash it stays within 3 mm.
  set_tests_properties(example_move_to_camera_point PROPERTIES
    FIXTURES_REQUIRED example_calibration
    PASS_REGULAR_EXPRESSION "landed .* [0-2]\\.[0-9][0-9] mm from the target")
endif()
