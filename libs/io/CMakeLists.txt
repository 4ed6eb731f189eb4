add_library(rc_io STATIC src/ply.cpp src/pcd.cpp src/output_path.cpp src/json.cpp)
target_include_directories(rc_io PUBLIC include)
