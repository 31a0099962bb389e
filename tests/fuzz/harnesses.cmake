# The fuzz harnesses (tests/fuzz/fuzz_<name>.cpp), shared by tests/fuzz/CMakeLists.txt (libFuzzer
# builds) and tests/CMakeLists.txt (regression replays in every build).
set(MRAC_FUZZ_HARNESSES bvh asf amc c3d npz robot params h5)
