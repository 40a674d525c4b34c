# tofarm::studies: experiments run on the simulator that the CLI, the benchmarks and the
# examples share: a calibration and its evaluation against the truth, and the paper's
# Table 1 precision experiment.
add_library(tofarm_studies bench_scenes.cc goto_study.cc pick_study.cc simulated_calibration.cc precision_experiment.cc)
add_library(tofarm::studies ALIAS tofarm_studies)
target_link_libraries(tofarm_studies PUBLIC tofarm::calib tofarm::sim tofarm::targets tofarm::control tofarm::objects
  tofarm::motion)

tofarm_add_test(tofarm_studies simulated_calibration_test)
tofarm_add_test(tofarm_studies procedure_fault_test)
tofarm_add_test(tofarm_studies session_calibration_test)
