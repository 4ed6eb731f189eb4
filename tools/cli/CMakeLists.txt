# rc_cli: the C++ tools' command-line reader (header only: include/rc/cli/args.hpp).
add_library(rc_cli INTERFACE)
target_include_directories(rc_cli INTERFACE include)
