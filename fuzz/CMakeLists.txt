# libFuzzer targets, one per parser or decoder of outside input (docs/fuzzing.md).
#
# With TOFARM_FUZZ=ON (Clang; `make fuzz`, `make test-fuzz`) each is a libFuzzer program,
# bin/<name>_fuzzer, and ctest runs a short smoke of each on its seeds. In the normal builds
# each is linked with replay_main.cc instead and ctest runs it once on every seed and every
# kept crash (fuzz/corpus/<name>, fuzz/regressions/<name>), so a regression fails the
# ordinary suite too.
set(TOFARM_FUZZ_SMOKE_SECONDS 4 CACHE STRING "Seconds of fuzzing per target in the smoke test")

function(tofarm_add_fuzzer name)
  set(target ${name}_fuzzer)
  if(TOFARM_FUZZ)
    add_executable(${target} ${target}.cc)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  elseif(TOFARM_BUILD_TESTS)
    add_executable(${target} ${target}.cc replay_main.cc)
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  else()
    return()
  endif()
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${ARGN})
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  # Git keeps no empty folder: a target with no kept crash yet has no regressions/<name>.
  set(kept)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set(kept ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  if(TOFARM_FUZZ)
    add_dependencies(fuzzers ${target})
    add_test(NAME fuzz_smoke_${name}
      COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/run_fuzzer.sh $<TARGET_FILE:${target}>
        ${TOFARM_FUZZ_SMOKE_SECONDS} ${CMAKE_BINARY_DIR}/fuzz-smoke/${name} ${seeds} ${kept})
  else()
    add_test(NAME fuzz_replay_${name} COMMAND ${target} ${seeds} ${kept})
  endif()
endfunction()

if(TOFARM_FUZZ)
  add_custom_target(fuzzers)
endif()
tofarm_add_fuzzer(scene_yaml tofarm::sim)
tofarm_add_fuzzer(arm_yaml tofarm::arm)
tofarm_add_fuzzer(calibration_yaml tofarm::calib)
tofarm_add_fuzzer(sr4000_dat tofarm::tof)
tofarm_add_fuzzer(png16 tofarm::tof)
tofarm_add_fuzzer(ssc32_emulator tofarm::control)
tofarm_add_fuzzer(ssc32_replies tofarm::control)
tofarm_add_fuzzer(pulse_assignments tofarm::arm)
tofarm_add_fuzzer(report_inputs tofarm::report)
