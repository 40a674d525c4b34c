# tofarm::control: the servo-controller interface (servo_controller.h), the SSC-32 driver
# over a serial port, and an SSC-32 emulator for tests and for trying the tools without a board.
add_library(tofarm_control interruptible_controller.cc joint_commander.cc serial_port.cc ssc32_controller.cc ssc32_emulator.cc
  ssc32_protocol.cc)
add_library(tofarm::control ALIAS tofarm_control)
target_include_directories(tofarm_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tofarm_control PUBLIC tofarm::arm Threads::Threads)

tofarm_add_test(tofarm_control ssc32_protocol_test)
tofarm_add_test(tofarm_control ssc32_emulator_test)
tofarm_add_test(tofarm_control ssc32_controller_test)
tofarm_add_test(tofarm_control joint_commander_test)
tofarm_add_test(tofarm_control interruptible_controller_test)
