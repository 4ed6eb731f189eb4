# rc-manager: the managerComp-like GUI over rc_deploy (Qt 5 Widgets; never Qt 6, PCL/VTK use Qt 5).
find_package(Qt5 5.15 REQUIRED COMPONENTS Core Gui Widgets)
set(CMAKE_AUTOMOC ON)

add_library(rc_manager_gui STATIC manager_window.cpp workers.cpp views.cpp
            manager_window.hpp workers.hpp views.hpp)
target_include_directories(rc_manager_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_manager_gui PUBLIC rc_deploy Qt5::Widgets PRIVATE rc_interfaces rc_runtime Eigen3::Eigen)

add_executable(rc-manager main.cpp)
target_link_libraries(rc-manager PRIVATE rc_manager_gui)

if(RC_BUILD_TESTS)
  find_package(Qt5 5.15 REQUIRED COMPONENTS Test)
  set(gui_tests ${PROJECT_SOURCE_DIR}/tests/gui)
  add_executable(test_manager_gui ${gui_tests}/test_manager_gui.cpp)
  target_link_libraries(test_manager_gui PRIVATE rc_manager_gui rc_interfaces Qt5::Test)
  # The script starts its own X server (xvfb-run); without one it exits 77 and the test is skipped.
  add_test(NAME manager_gui COMMAND ${gui_tests}/run_under_xvfb.sh $<TARGET_FILE:test_manager_gui>)
  set_tests_properties(manager_gui PROPERTIES LABELS gui SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "RC_ROOT=${PROJECT_SOURCE_DIR};RC_BUILD_DIR=${PROJECT_BINARY_DIR}")
  # Every action in every state of the components (issue 17 §1): needs the components built.
  add_executable(test_manager_states ${gui_tests}/test_manager_states.cpp)
  target_link_libraries(test_manager_states PRIVATE rc_manager_gui rc_interfaces Qt5::Test)
  add_test(NAME manager_gui_states COMMAND ${gui_tests}/run_under_xvfb.sh $<TARGET_FILE:test_manager_states>)
  set_tests_properties(manager_gui_states PROPERTIES LABELS "gui;reliability" SKIP_RETURN_CODE 77 TIMEOUT 400
    RUN_SERIAL TRUE ENVIRONMENT "RC_ROOT=${PROJECT_SOURCE_DIR};RC_BUILD_DIR=${PROJECT_BINARY_DIR}")
  # The victims list against a real fusion over Ice and a mapper of known correction (docs/victims.md).
  add_executable(test_manager_victims ${gui_tests}/test_manager_victims.cpp)
  target_link_libraries(test_manager_victims PRIVATE rc_manager_gui rc_interfaces Qt5::Test)
  add_test(NAME manager_gui_victims COMMAND ${gui_tests}/run_under_xvfb.sh $<TARGET_FILE:test_manager_victims>)
  set_tests_properties(manager_gui_victims PROPERTIES LABELS gui SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "RC_ROOT=${PROJECT_SOURCE_DIR};RC_BUILD_DIR=${PROJECT_BINARY_DIR}")
endif()
