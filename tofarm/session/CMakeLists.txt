# tofarm::session: recorded sessions (manifest, captures as .npy images), recording and
# playback through the tof::Camera and control::ServoController interfaces.
add_library(tofarm_session capture_file.cc manifest.cc playback.cc recording.cc session_writer.cc)
add_library(tofarm::session ALIAS tofarm_session)
target_link_libraries(tofarm_session PUBLIC tofarm::tof tofarm::control tofarm::common)

tofarm_add_test(tofarm_session manifest_test)
tofarm_add_test(tofarm_session session_writer_test)
tofarm_add_test(tofarm_session playback_test)
