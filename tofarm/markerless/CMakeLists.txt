# tofarm::markerless: the markerless calibration's estimator (issue #20): the arm's solid
# shape fitted to the procedure's point clouds (Ceres, as tofarm::calib's refinement).
add_library(tofarm_markerless arm_fit.cc markerless_calibration.cc)
add_library(tofarm::markerless ALIAS tofarm_markerless)
target_link_libraries(tofarm_markerless PUBLIC tofarm::calib tofarm::arm tofarm::tof tofarm::common Ceres::ceres)

tofarm_add_test(tofarm_markerless arm_fit_test)
tofarm_add_test(tofarm_markerless markerless_calibration_test tofarm::sim tofarm::studies)
