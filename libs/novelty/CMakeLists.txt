# Novelty detection: voxel pyramid, EM Gaussian mixtures, exact EMD (own transportation simplex),
# change segmentation and clustering, superquadric fitting, a software render. Pure C++ (Eigen,
# TBB, nanoflann; OpenCV core/imgproc/imgcodecs only in render.cpp).
file(GLOB RC_NOVELTY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(rc_novelty STATIC ${RC_NOVELTY_SOURCES})
target_include_directories(rc_novelty PUBLIC include PRIVATE src)
find_package(TBB REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
target_include_directories(rc_novelty SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rc_novelty PUBLIC Eigen3::Eigen rc_io PRIVATE TBB::tbb Threads::Threads
  opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_features(rc_novelty PUBLIC cxx_std_17)
# `#pragma omp simd` only (vectorised reductions in the E step's screening); no OpenMP runtime.
target_compile_options(rc_novelty PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fopenmp-simd>)
