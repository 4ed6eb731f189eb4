# The novelty experiment's driver (maps from simulated runs through the mapper: rc_lab_room_sweeps
# of tools/experiments/lab-room and rc_mapping), and the simulated maps the benchmark uses.
add_library(rc_novelty_sim STATIC sim.cpp)
target_include_directories(rc_novelty_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(TBB REQUIRED)
target_link_libraries(rc_novelty_sim PUBLIC rc_simulation rc_geometry Eigen3::Eigen PRIVATE TBB::tbb)
add_executable(experiment_novelty experiment_novelty.cpp)
target_link_libraries(experiment_novelty PRIVATE rc_lab_room_sweeps rc_mapping rc_novelty rc_simulation rc_geometry rc_io rc_cli)
