# formats/: readers and writers (URDF via urdfdom, robot config and JSON via nlohmann-json, MJCF
# writer for MuJoCo, plain text).
find_package(urdfdom REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

find_package(HDF5 REQUIRED COMPONENTS C)
# zlib's crc32 for the zip container of the .npz exports (npz_writer.cpp: stored entries need their
# CRC-32). HDF5 links zlib already (Debian zlib1g-dev is a dependency of libhdf5-dev); named here because
# formats calls it itself and must not rely on HDF5's link line.
find_package(ZLIB REQUIRED)
set(MRAC_HDF5_VERSION "${HDF5_VERSION}" CACHE INTERNAL "HDF5 version found (mrac --version)")

add_library(mrac_formats
  mrac/formats/sha256.cpp
  mrac/formats/atomic_file.cpp
  mrac/formats/row_spill_file.cpp
  mrac/formats/regular_file.cpp
  mrac/formats/share_dir.cpp
  mrac/formats/hdf5_writer.cpp
  mrac/formats/hdf5_reader.cpp
  mrac/formats/report_writer.cpp
  mrac/formats/report_reader.cpp
  mrac/formats/robot_csv.cpp
  mrac/formats/html_report.cpp
  mrac/formats/page_record.cpp
  mrac/formats/robot_snapshots.cpp
  mrac/formats/clip_reader.cpp
  mrac/formats/urdf_reader.cpp
  mrac/formats/robot_loader.cpp
  mrac/formats/mjcf_writer.cpp
  mrac/formats/bvh_reader.cpp
  mrac/formats/bvh_writer.cpp
  mrac/formats/asf_amc_reader.cpp
  mrac/formats/c3d_reader.cpp
  mrac/formats/marker_skeleton.cpp
  mrac/formats/skeleton_map.cpp
  mrac/formats/npz_reader.cpp
  mrac/formats/npz_writer.cpp
  mrac/formats/smpl_reader.cpp
  mrac/formats/export_motion.cpp
  mrac/formats/export_npz.cpp
  mrac/formats/export_mujoco.cpp
  mrac/formats/export_ros2.cpp
  mrac/formats/export_files.cpp
  mrac/formats/robot_viewer.cpp
)
add_library(mrac::formats ALIAS mrac_formats)
set_target_properties(mrac_formats PROPERTIES EXPORT_NAME formats)
target_include_directories(mrac_formats PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# package:// URDFs (robot_loader.cpp): the default description path after $MRAC_ROBOT_PATH.
target_compile_definitions(mrac_formats PRIVATE MRAC_ROBOT_PATH_DEFAULT="${MRAC_ROBOT_PATH_DEFAULT}")
# mrac's own models/ and data/ at run time (share_dir.cpp, the one place that knows them): the install
# layout relative to the executable, then the source tree (run from the build tree), then the configured
# install location.
file(RELATIVE_PATH _mrac_share_from_bindir "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/mrac")
set_source_files_properties(mrac/formats/share_dir.cpp PROPERTIES COMPILE_DEFINITIONS
  "MRAC_SHARE_FROM_BINDIR=\"${_mrac_share_from_bindir}\";MRAC_SOURCE_SHARE_DIR=\"${PROJECT_SOURCE_DIR}\";MRAC_INSTALL_SHARE_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/mrac\"")
target_include_directories(mrac_formats SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
# report_reader.hpp shows nlohmann::json; urdfdom and HDF5 stay inside. urdfdom as its target, found
# again by the installed mracConfig.cmake; HDF5 as the library files found here (its target would need
# FindHDF5 again, which probes with a C compiler: a C++-only project could not find_package(mrac)).
target_link_libraries(mrac_formats PUBLIC mrac::core nlohmann_json::nlohmann_json
                      PRIVATE urdfdom::urdfdom_model ${HDF5_C_LIBRARIES} ZLIB::ZLIB $<BUILD_INTERFACE:mrac::warnings>)
