add_library(tofarm_targets segmentation.cc centroid.cc identification.cc target_finder.cc exposure.cc disc_visibility.cc precise_capture.cc
  precision_bound.cc)
add_library(tofarm::targets ALIAS tofarm_targets)
target_link_libraries(tofarm_targets PUBLIC tofarm::tof tofarm::arm tofarm::common)

tofarm_add_test(tofarm_targets segmentation_test)
tofarm_add_test(tofarm_targets centroid_test)
tofarm_add_test(tofarm_targets identification_test)
tofarm_add_test(tofarm_targets precision_bound_test)
tofarm_add_test(tofarm_targets target_finder_test)
tofarm_add_test(tofarm_targets exposure_test)
tofarm_add_test(tofarm_targets disc_visibility_test)
tofarm_add_test(tofarm_targets precise_capture_test)
