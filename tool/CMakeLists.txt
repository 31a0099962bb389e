# tool/: the mrac CLI (CLI11). main.cpp wires subcommands; one file per subcommand.
find_package(CLI11 REQUIRED)
add_executable(mrac main.cpp cmd_inspect.cpp)
target_link_libraries(mrac PRIVATE mrac::formats mrac::core CLI11::CLI11 mrac::warnings)
target_compile_definitions(mrac PRIVATE MRAC_DEFAULT_ROBOT="${PROJECT_SOURCE_DIR}/models/asimo")
