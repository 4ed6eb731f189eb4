# The experiments' shared Python parts (the drivers themselves run from tools/rc experiment).
add_test(NAME experiments_seedtable COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_seedtable.py)
set_tests_properties(experiments_seedtable PROPERTIES LABELS unit ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
