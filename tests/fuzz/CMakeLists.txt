# libFuzzer harnesses (MRAC_FUZZ=ON, clang): one executable per harness, fuzz_<name>, linked with
# -fsanitize=fuzzer (the libraries are instrumented with fuzzer-no-link, address and undefined by the
# top-level CMakeLists). scripts/fuzz.sh runs them; docs/robustness.md has the counts and findings.
# The same harness sources are replayed over tests/fuzz/regressions/ in every build (tests/CMakeLists.txt).
include(${CMAKE_CURRENT_SOURCE_DIR}/harnesses.cmake)
foreach(h IN LISTS MRAC_FUZZ_HARNESSES)
  add_executable(fuzz_${h} fuzz_${h}.cpp)
  target_link_libraries(fuzz_${h} PRIVATE mrac::formats mrac::core mrac::warnings)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${h} PRIVATE MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endforeach()
target_link_libraries(fuzz_params PRIVATE mrac::tool_settings)
# fuzz_h5: the output-file readers with the tool's report rebuilding, on files mutated with the HDF5 library.
find_package(HDF5 REQUIRED COMPONENTS C)
target_link_libraries(fuzz_h5 PRIVATE mrac::tool_settings ${HDF5_C_LIBRARIES})
target_include_directories(fuzz_h5 SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
