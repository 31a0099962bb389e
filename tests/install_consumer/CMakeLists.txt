# A project of its own using an installed mrac, as a user's would (tests/install_check.sh builds it
# with CMAKE_PREFIX_PATH set to the install prefix): find_package, the exported targets, the share folder.
cmake_minimum_required(VERSION 3.20)
project(mrac_install_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mrac 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE mrac::formats mrac::core)
target_compile_definitions(consumer PRIVATE CONSUMER_SHARE_DIR="${mrac_SHARE_DIR}")
if(CONSUMER_ALL_HEADERS)
  target_sources(consumer PRIVATE ${CONSUMER_ALL_HEADERS})  # install_check.sh: every installed header, once
endif()
