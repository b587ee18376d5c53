# vdb_photon libFuzzer targets (see docs/robustness.md; `make fuzz` builds and runs them).
#
# Configure with clang and VDB_PHOTON_BUILD_FUZZERS=ON; the Makefile passes
#   CXX=clang++-14  CMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined ..."
# so the core library is instrumented for coverage and sanitizers; the targets themselves link
# libFuzzer's main with -fsanitize=fuzzer. Sources end in .cc so that the gtest glob of
# tests/CMakeLists.txt (tests/**/*.cpp) leaves them out.
#   fuzz_scene       loadSceneFile on arbitrary bytes           seeds: corpus/scene
#   fuzz_vdb         VDB reading + a 4x4 photon render          seeds: corpus/vdb
#   make_fuzz_seeds  rewrites corpus/vdb from vdb_samples/ (run by hand)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "VDB_PHOTON_BUILD_FUZZERS needs clang (libFuzzer): configure with CXX=clang++-14")
endif()

add_executable(fuzz_scene fuzz_scene.cc)
target_link_libraries(fuzz_scene PRIVATE vdbphoton_core)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
vdbp_openvdb_pch(fuzz_scene)

add_executable(fuzz_vdb fuzz_vdb.cc ${PROJECT_SOURCE_DIR}/tests/support/test_scenes.cpp)
target_include_directories(fuzz_vdb PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(fuzz_vdb PRIVATE vdbphoton_core)
target_link_options(fuzz_vdb PRIVATE -fsanitize=fuzzer)
vdbp_openvdb_pch(fuzz_vdb)

add_executable(make_fuzz_seeds make_seeds.cc)
target_link_libraries(make_fuzz_seeds PRIVATE vdbphoton_core OpenVDB::openvdb)  # vdb_templates.h
vdbp_openvdb_pch(make_fuzz_seeds)
