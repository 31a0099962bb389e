# tool/: the mrac CLI (CLI11). main.cpp wires subcommands; one file per subcommand.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# The flags shared by run and batch, the --params JSON reader, the clip simulation set-up and the
# reopening of an output file (clip_file: report, verify), as a library: the fuzz harnesses
# (tests/fuzz/fuzz_params.cpp, fuzz_h5.cpp) and the tests call them without main.
add_library(mrac_tool_settings STATIC run_settings.cpp verify_clip.cpp mujoco_log.cpp clip_file.cpp)
add_library(mrac::tool_settings ALIAS mrac_tool_settings)
target_include_directories(mrac_tool_settings PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrac_tool_settings PUBLIC mrac::formats mrac::core CLI11::CLI11 nlohmann_json::nlohmann_json
                      PRIVATE mrac::warnings)
if(MRAC_WITH_MUJOCO)
  target_link_libraries(mrac_tool_settings PUBLIC mrac::verify PRIVATE mujoco::mujoco)
endif()
# --version: the commit (regenerated at every build, rewritten only when it changes), the compiler and
# build type, and the optional parts with their versions (tool/version.cpp).
add_custom_target(mrac_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/build_commit.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/build_commit.hpp
  COMMENT "mrac: the commit for --version")
add_executable(mrac main.cpp version.cpp cmd_run.cpp cmd_batch.cpp cmd_report.cpp cmd_inspect.cpp cmd_robots.cpp cmd_formats.cpp cmd_verify.cpp cmd_merge.cpp cmd_export.cpp folder_lock.cpp batch_summary.cpp slurm_jobs.cpp)
add_dependencies(mrac mrac_build_info)
target_include_directories(mrac PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS
  "MRAC_BUILD_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\";MRAC_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";MRAC_BUILD_HDF5=\"${MRAC_HDF5_VERSION}\";MRAC_BUILD_IPOPT=\"${MRAC_IPOPT_VERSION}\";MRAC_BUILD_IPOPT_HSL=${MRAC_IPOPT_HSL}")
target_link_libraries(mrac PRIVATE mrac::tool_settings mrac::formats mrac::core mrac::optimise CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads mrac::warnings)
