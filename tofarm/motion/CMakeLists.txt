# tofarm::motion: moves to camera-frame points with closed-loop correction. It drives the arm
# through the joint commander and sees through a tof::Camera; the simulator is linked by its
# tests only.
add_library(tofarm_motion goto.cc pick.cc)
add_library(tofarm::motion ALIAS tofarm_motion)
target_link_libraries(tofarm_motion PUBLIC tofarm::control tofarm::targets tofarm::arm tofarm::tof
  tofarm::common)

# goto_test drives the simulated cell through tofarm::studies (its tests only).
tofarm_add_test(tofarm_motion goto_test tofarm::studies)
