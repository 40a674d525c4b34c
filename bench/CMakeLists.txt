# Google Benchmark programs and accuracy studies. Each prints its figures and their ratio
# to a baseline measured in the same run. OpenCV and orocos KDL are used only here.
find_package(benchmark REQUIRED)

# tofarm::targets: centroid estimators on analytic discs (bias, noise, saturation).
add_executable(centroid_study centroid_study.cc)
target_link_libraries(centroid_study PRIVATE tofarm::targets)

# tofarm::arm: closed-form IK and FK against orocos KDL's LMA IK and recursive FK.
find_package(orocos_kdl REQUIRED)
add_executable(kinematics_bench kinematics_bench.cc)
target_include_directories(kinematics_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(kinematics_bench PRIVATE tofarm::arm benchmark::benchmark ${orocos_kdl_LIBRARIES})

# tofarm::tof: AMCW demodulation of one SR4000 frame against a memcpy of the same bytes.
add_executable(demodulate_bench demodulate_bench.cc)
target_link_libraries(demodulate_bench PRIVATE tofarm::tof benchmark::benchmark)

# tofarm::targets: four raw captures -> named targets, against the same steps with OpenCV.
# Debian's libopencv-{core,imgproc}-dev ship no OpenCVConfig.cmake (that is in libopencv-dev),
# so fall back to the headers and libraries themselves.
find_package(OpenCV QUIET COMPONENTS core imgproc)
if(NOT OpenCV_FOUND)
  find_path(TOFARM_OPENCV_INCLUDE opencv2/imgproc.hpp PATH_SUFFIXES opencv4)
  find_library(TOFARM_OPENCV_CORE opencv_core)
  find_library(TOFARM_OPENCV_IMGPROC opencv_imgproc)
  if(TOFARM_OPENCV_INCLUDE AND TOFARM_OPENCV_CORE AND TOFARM_OPENCV_IMGPROC)
    set(OpenCV_FOUND TRUE)
    set(OpenCV_INCLUDE_DIRS ${TOFARM_OPENCV_INCLUDE})
    set(OpenCV_LIBS ${TOFARM_OPENCV_IMGPROC} ${TOFARM_OPENCV_CORE})
  endif()
endif()
if(OpenCV_FOUND)
  add_executable(targets_bench targets_bench.cc)
  target_include_directories(targets_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(targets_bench PRIVATE tofarm::targets benchmark::benchmark ${OpenCV_LIBS})
else()
  message(WARNING "OpenCV core/imgproc not found: targets_bench is not built")
endif()

# tofarm::sim: one simulated SR4000 frame (4x4 supersampled rays) and further noisy frames.
add_executable(sim_sensor_bench sim_sensor_bench.cc)
target_link_libraries(sim_sensor_bench PRIVATE tofarm::sim benchmark::benchmark)

# tofarm::calib: the calibration's accuracy bar on seeded simulated scenes (issue #6).
add_executable(calibration_bench calibration_bench.cc)
target_link_libraries(calibration_bench PRIVATE tofarm::studies)

# Issue #20: the markerless calibration beside the disc-based one on three bench scenes.
add_executable(markerless_study markerless_study.cc)
target_link_libraries(markerless_study PRIVATE tofarm::markerless tofarm::studies)

# tofarm::sim with the MuJoCo world: one default-scene frame through mj_ray vs World::Cast,
# and further noisy frames of the static pose.
add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE tofarm::sim tofarm::control)

# tofarm::targets on the simulator: accuracy against truth and saturation on the default scene.
add_executable(targets_accuracy targets_accuracy.cc)
target_link_libraries(targets_accuracy PRIVATE tofarm::targets tofarm::sim)

# The Table 1 experiment (tofarm/studies/precision_experiment.h) with the simulator's noise
# sources one at a time, and the lateral scatter against the fitted plane's tilt (issue #4).
add_executable(precision_study precision_study.cc)
target_link_libraries(precision_study PRIVATE tofarm::studies)

# tofarm::motion on the simulator: goto's landed error with and without the camera's correction.
add_executable(goto_bench goto_bench.cc)
target_link_libraries(goto_bench PRIVATE tofarm::studies)

add_executable(pick_bench pick_bench.cc)
target_link_libraries(pick_bench PRIVATE tofarm::studies)

# tofarm::targets on the simulator off the default view (issue #18): random oblique cameras,
# partly hidden discs and exposure control from any starting integration time.
add_executable(target_views_study target_views_study.cc)
target_link_libraries(target_views_study PRIVATE tofarm::targets tofarm::sim tofarm::studies)

# Issue #19: the calibration on the default, oblique and 1.3 m scenes with the sensor's
# systematic-error and realism profiles on and off, against the simulator's truth.
add_executable(sensor_errors_study sensor_errors_study.cc)
target_link_libraries(sensor_errors_study PRIVATE tofarm::studies)
