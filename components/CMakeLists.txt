# The component runtime, then every folder here with a CMakeLists.txt: one component each, declared
# by one rc_add_component() call (cmake/RcComponent.cmake).
add_subdirectory(runtime)
rc_add_subfolders(EXCEPT runtime)
