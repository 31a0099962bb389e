find_package(GTest REQUIRED)
include(GoogleTest)

# One helper for every test executable: links the libraries, passes the model and corpus folders.
function(mrac_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE mrac::formats mrac::core GTest::gtest GTest::gtest_main mrac::warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MRAC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
    MRAC_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    MRAC_CORPUS_DIR="${MRAC_CORPUS_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

mrac_add_test(test_spatial SOURCES test_spatial.cpp)
mrac_add_test(test_dynamics SOURCES test_dynamics.cpp)
mrac_add_test(test_robots SOURCES test_robots.cpp)
mrac_add_test(test_bad_model SOURCES test_bad_model.cpp)
mrac_add_test(test_no_alloc SOURCES test_no_alloc.cpp)
mrac_add_test(test_ik_parts SOURCES test_ik_parts.cpp)
mrac_add_test(test_ik SOURCES test_ik.cpp)
mrac_add_test(test_ik_no_alloc SOURCES test_ik_no_alloc.cpp)
