rc_add_unit_test(test_calibration
  SOURCES test_calibration.cpp test_camera_yaml.cpp
  LIBS rc_calibration)
rc_add_unit_test(test_extrinsics
  SOURCES test_extrinsics.cpp test_board_pairs.cpp test_board_outline.cpp
  LIBS rc_calibration rc_simulation rc_geometry)
rc_add_unit_test(test_target
  SOURCES test_target.cpp
  LIBS rc_calibration)
# Real chessboard photographs (../shared/data/opencv-chessboard) and thermal views
# (../shared/data/thermal-board); RC_SHARED_DATA overrides at run time.
target_compile_definitions(test_calibration PRIVATE RC_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
target_compile_definitions(test_target PRIVATE RC_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")

# The command-line tool: the real set end to end (skipped, code 77, where the data is absent), and
# bad input giving a non-zero exit. With outlier rejection (the default) left02's bad corners go
# (5 of them beyond 1.5 px; the corner rule is 3.4 x the noise from the median residual, 0.45 px
# here): 48 of its 54 are kept, at 0.15 px; with --keep-outliers every corner is used, as in
# OpenCV's sample.
set(rc_calib_data "${CMAKE_SOURCE_DIR}/../shared/data/opencv-chessboard")
add_test(NAME rc_calibrate_cli_real
  COMMAND sh -c "[ -f '${rc_calib_data}/left01.jpg' ] || { echo 'real data absent: skipped'; exit 77; }; \
'$<TARGET_FILE:rc-calibrate>' intrinsics --images '${rc_calib_data}/left*.jpg' --board 9x6 --square 0.025 \
--fix-aspect --out '${CMAKE_CURRENT_BINARY_DIR}/left_cli.yml' > '${CMAKE_CURRENT_BINARY_DIR}/left_cli.log' || exit 1; \
cat '${CMAKE_CURRENT_BINARY_DIR}/left_cli.log'; grep -q 'used 13 of 13 images (0 without a board, 0 rejected' '${CMAKE_CURRENT_BINARY_DIR}/left_cli.log' && \
grep -Eq 'left02.jpg used +4[0-9]/ 54 corners' '${CMAKE_CURRENT_BINARY_DIR}/left_cli.log' && \
grep -q '^camera_matrix:' '${CMAKE_CURRENT_BINARY_DIR}/left_cli.yml' || exit 1; \
'$<TARGET_FILE:rc-calibrate>' intrinsics --images '${rc_calib_data}/left*.jpg' --board 9x6 --square 0.025 \
--fix-aspect --keep-outliers --out '${CMAKE_CURRENT_BINARY_DIR}/left_cli_all.yml' | grep -q 'used 13 of 13 images'")
set_tests_properties(rc_calibrate_cli_real PROPERTIES SKIP_RETURN_CODE 77 LABELS unit)
# Bad input: exit 2 with one line on stderr naming the command, nothing written.
add_test(NAME rc_calibrate_cli_bad_board
  COMMAND sh -c "rm -f '${CMAKE_CURRENT_BINARY_DIR}/bad.yml'; \
'$<TARGET_FILE:rc-calibrate>' intrinsics --images '${rc_calib_data}/left*.jpg' --board 9x1 --square 0.025 \
--out '${CMAKE_CURRENT_BINARY_DIR}/bad.yml' 2> '${CMAKE_CURRENT_BINARY_DIR}/bad.err'; rc=$?; \
cat '${CMAKE_CURRENT_BINARY_DIR}/bad.err'; [ $rc -eq 2 ] && [ ! -e '${CMAKE_CURRENT_BINARY_DIR}/bad.yml' ] && \
[ $(wc -l < '${CMAKE_CURRENT_BINARY_DIR}/bad.err') -eq 1 ] && grep -q '^rc-calibrate intrinsics: .*9x1' '${CMAKE_CURRENT_BINARY_DIR}/bad.err'")
set_tests_properties(rc_calibrate_cli_bad_board PROPERTIES LABELS unit)
add_test(NAME rc_calibrate_cli_bad_number
  COMMAND sh -c "'$<TARGET_FILE:rc-calibrate>' intrinsics --images '/nonexistent/*.jpg' --board 9x6 --square abc \
--out '${CMAKE_CURRENT_BINARY_DIR}/bad2.yml'; [ $? -eq 2 ] && [ ! -e '${CMAKE_CURRENT_BINARY_DIR}/bad2.yml' ]")
set_tests_properties(rc_calibrate_cli_bad_number PROPERTIES LABELS unit)
add_test(NAME rc_calibrate_cli_thermal_pan_bad
  COMMAND sh -c "'$<TARGET_FILE:rc-calibrate>' thermal-pan --camera /nonexistent/t.yml --views /nonexistent/v.csv \
--nominal '0 0 0 0 0 0' --out '${CMAKE_CURRENT_BINARY_DIR}/bad3.yml'; [ $? -eq 2 ]")
set_tests_properties(rc_calibrate_cli_thermal_pan_bad PROPERTIES LABELS unit)

# The new subcommands end to end on simulated data: the experiment driver renders and sweeps a
# small set (3 board poses, 1 run) into a folder, then rc-calibrate extrinsics and thermal-pan
# calibrate from those files alone. Slow (~1 min): labelled experiment, not unit.
set(rc_calib_sim "${CMAKE_CURRENT_BINARY_DIR}/sim")
add_test(NAME rc_calibrate_cli_simulated
  COMMAND sh -c "rm -rf '${rc_calib_sim}' && \
'$<TARGET_FILE:rc-experiment-calibration>' --root '${CMAKE_SOURCE_DIR}' --out '${rc_calib_sim}/exp.json' --runs 1 \
--rgb-views 10 --thermal-views 10 --poses 4 --sweep-lines 360 --hard-views 4 --dump '${rc_calib_sim}' --yaml-dir '${rc_calib_sim}' --real-data /nonexistent --thermal-real /nonexistent > /dev/null 2>&1 || exit 1; \
'$<TARGET_FILE:rc-calibrate>' extrinsics --camera '${rc_calib_sim}/rgb.yml' --sweeps '${rc_calib_sim}/pair_*.ply' \
--images '${rc_calib_sim}/pair_*.png' --out '${rc_calib_sim}/laser_rgb_cli.yml' || exit 1; \
'$<TARGET_FILE:rc-calibrate>' thermal-pan --camera '${rc_calib_sim}/thermal.yml' --views '${rc_calib_sim}/pan_views.csv' \
--nominal '0.03 0 0.05 0 0 0' --portrait --out '${rc_calib_sim}/pan_cli.yml' || exit 1; \
grep -q '^T_camera_laser:' '${rc_calib_sim}/laser_rgb_cli.yml' && grep -q '^T_pan_camera:' '${rc_calib_sim}/pan_cli.yml'")
set_tests_properties(rc_calibrate_cli_simulated PROPERTIES LABELS experiment TIMEOUT 400)
add_test(NAME rc_calibrate_cli_extrinsics_bad
  COMMAND sh -c "'$<TARGET_FILE:rc-calibrate>' extrinsics --camera /nonexistent/cam.yml --sweeps '/nonexistent/*.ply' \
--images '/nonexistent/*.png' --out '${CMAKE_CURRENT_BINARY_DIR}/x.yml'; [ $? -eq 2 ]")
set_tests_properties(rc_calibrate_cli_extrinsics_bad PROPERTIES LABELS unit)
add_test(NAME rc_calibrate_cli_unknown_command COMMAND rc-calibrate frobnicate)
set_tests_properties(rc_calibrate_cli_unknown_command PROPERTIES WILL_FAIL TRUE LABELS unit)
# The rotating laser's mount from its own sweeps, against a known synthetic mount error (seconds).
rc_add_unit_test(test_laser_mount
  SOURCES test_laser_mount.cpp
  LIBS rc_calibration)
# The pan table's axis against the laser, against a known synthetic rig (a second).
rc_add_unit_test(test_pan_axis
  SOURCES test_pan_axis.cpp
  LIBS rc_calibration)
# The laser's rigid placement on the robot by hand-eye calibration, against a known X (a second).
rc_add_unit_test(test_laser_mount_placement
  SOURCES test_laser_mount_placement.cpp
  LIBS rc_calibration)
# rc-calibrate laser-placement end to end on a synthetic recorded drive with a known placement
# error (seconds), its refusals and bad input, and placement_rig.hpp's pieces.
rc_add_unit_test(test_laser_placement_cli
  SOURCES test_laser_placement_cli.cpp
  LIBS rc_calibration rc_recording rc_geometry)
target_compile_definitions(test_laser_placement_cli PRIVATE RC_CALIBRATE_BIN="$<TARGET_FILE:rc-calibrate>")
add_dependencies(test_laser_placement_cli rc-calibrate)
