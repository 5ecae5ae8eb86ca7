# SPDX-License-Identifier: MIT
# The HDF5 archive of a job: plain records in, one file per job out (and back). No engine, no DDS,
# so the client can read archives too (`winnow export --archive`).
add_library(winnow_archive STATIC src/archive.cpp src/archive_folder.cpp src/sealed_file.cpp src/xdmf.cpp)
add_library(winnow::archive ALIAS winnow_archive)
target_include_directories(winnow_archive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(ZLIB REQUIRED)  # crc32() of the archive seal (HDF5 links zlib already)
target_link_libraries(winnow_archive PRIVATE hdf5::hdf5_cpp hdf5::hdf5 ZLIB::ZLIB)
winnow_target_defaults(winnow_archive)

# Checkpoints of running experiments (checkpoint.hpp): an engine::StateRecord in a sealed HDF5
# file. Apart from the archive library so that the archive readers (the client) need no engine.
add_library(winnow_checkpoint STATIC src/checkpoint.cpp)
add_library(winnow::checkpoint ALIAS winnow_checkpoint)
target_include_directories(winnow_checkpoint PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_checkpoint PUBLIC winnow::engine PRIVATE winnow_archive hdf5::hdf5_cpp hdf5::hdf5)
winnow_target_defaults(winnow_checkpoint)
