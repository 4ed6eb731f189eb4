cmake_minimum_required(VERSION 3.20)
# C is needed by VTK's CMake config (pulled in through PCL by later modules).
project(rc3d VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(RC_BUILD_TESTS "Build the tests" ON)
option(RC_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(RC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RC_SANITIZE_THREAD "Build with ThreadSanitizer (tools/rc sanitize thread)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(RC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RC_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -g -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# rc_add_component(): one call per component (components/*/CMakeLists.txt).
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/RcComponent.cmake)
# rc_add_subfolders(): every folder with a CMakeLists.txt (components, unit tests, experiments).
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/RcFolders.cmake)

# Binaries land in build/bin so tools and tests find them in one place.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

if(RC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(libs)
add_subdirectory(interfaces)
add_subdirectory(components)
add_subdirectory(tools)
if(RC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
