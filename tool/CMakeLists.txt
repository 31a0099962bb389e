# tool/: the mrac CLI (CLI11). main.cpp wires subcommands; one file per subcommand.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
add_executable(mrac main.cpp run_settings.cpp cmd_run.cpp cmd_batch.cpp cmd_report.cpp cmd_inspect.cpp)
target_link_libraries(mrac PRIVATE mrac::formats mrac::core CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads mrac::warnings)
target_compile_definitions(mrac PRIVATE MRAC_DEFAULT_ROBOT="${PROJECT_SOURCE_DIR}/models/asimo")
