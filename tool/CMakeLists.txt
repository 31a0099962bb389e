# tool/: the mrac CLI (CLI11). main.cpp wires subcommands; one file per subcommand.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# The flags shared by run and batch, the --params JSON reader and the clip simulation set-up, as a
# library: the fuzz harness (tests/fuzz/fuzz_params.cpp) and the tests call applyParamsText without main.
add_library(mrac_tool_settings STATIC run_settings.cpp verify_clip.cpp mujoco_log.cpp)
add_library(mrac::tool_settings ALIAS mrac_tool_settings)
target_include_directories(mrac_tool_settings PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrac_tool_settings PUBLIC mrac::formats mrac::core CLI11::CLI11
                      PRIVATE nlohmann_json::nlohmann_json mrac::warnings)
target_compile_definitions(mrac_tool_settings PUBLIC MRAC_DEFAULT_ROBOT="${PROJECT_SOURCE_DIR}/models/asimo")
if(MRAC_WITH_MUJOCO)
  target_link_libraries(mrac_tool_settings PUBLIC mrac::verify PRIVATE mujoco::mujoco)
endif()
add_executable(mrac main.cpp clip_file.cpp cmd_run.cpp cmd_batch.cpp cmd_report.cpp cmd_inspect.cpp cmd_verify.cpp)
target_link_libraries(mrac PRIVATE mrac::tool_settings mrac::formats mrac::core CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads mrac::warnings)
