add_library(tofarm_tof amcw.cc camera.cc camera_model.cc frame.cc)
add_library(tofarm::tof ALIAS tofarm_tof)
target_link_libraries(tofarm_tof PUBLIC tofarm::common PRIVATE PNG::PNG)

tofarm_add_test(tofarm_tof camera_model_test)
