# tofarm::objects: new objects by range background subtraction and their location.
add_library(tofarm_objects arm_volume.cc background_model.cc change_detection.cc object_location.cc object_finder.cc)
add_library(tofarm::objects ALIAS tofarm_objects)
target_link_libraries(tofarm_objects PUBLIC tofarm::arm tofarm::tof tofarm::common)

# The tests render scenes with objects on the simulator.
tofarm_add_test(tofarm_objects background_model_test)
tofarm_add_test(tofarm_objects object_finder_test tofarm::sim)
