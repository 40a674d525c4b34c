add_library(tofarm_common file_io.cc json.cc number_format.cc quote.cc yaml.cc)
add_library(tofarm::common ALIAS tofarm_common)
# tofarm/common/version.h: generated from the project version.
configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/tofarm/common/version.h @ONLY)
target_include_directories(tofarm_common PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(tofarm_common PUBLIC Eigen3::Eigen yaml-cpp)

tofarm_add_test(tofarm_common yaml_test)
tofarm_add_test(tofarm_common json_test)
tofarm_add_test(tofarm_common file_io_test)
tofarm_add_test(tofarm_common fast_math_test)
tofarm_add_test(tofarm_common number_format_test)
tofarm_add_test(tofarm_common quote_test)
