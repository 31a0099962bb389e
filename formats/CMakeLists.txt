# formats/: readers and writers (URDF via urdfdom, robot config and JSON via nlohmann-json).
find_package(urdfdom REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(mrac_formats
  mrac/formats/urdf_reader.cpp
  mrac/formats/robot_loader.cpp
  mrac/formats/bvh_reader.cpp
  mrac/formats/bvh_writer.cpp
  mrac/formats/asf_amc_reader.cpp
)
add_library(mrac::formats ALIAS mrac_formats)
target_include_directories(mrac_formats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mrac_formats SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(mrac_formats PUBLIC mrac::core PRIVATE ${urdfdom_LIBRARIES} nlohmann_json::nlohmann_json
                      mrac::warnings)
