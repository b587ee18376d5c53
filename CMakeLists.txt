cmake_minimum_required(VERSION 3.18)
project(vdb_photon VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Build settings: C++17, Release by default, warnings on.
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
option(VDB_PHOTON_BUILD_TESTS "Build the gtest suite" ON)
option(VDB_PHOTON_BUILD_TOOLS "Build tools/ (sample generator, benchmarks)" ON)
option(VDB_PHOTON_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang only; see docs/robustness.md)" OFF)

add_compile_options(-Wall -Wextra -Wno-deprecated-declarations)

# ---------------------------------------------------------------------------
# Dependencies, all from Debian 12 packages (see scripts/install-deps.sh).
# ---------------------------------------------------------------------------
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)  # meshes (OBJ, PLY) for surfaces (src/surfaces/mesh_shape.cpp)
find_package(OpenEXR 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 QUIET)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)  # crc32: photon-map checksums, scene hashes (docs/farm.md)
# FLANN: header-only kd-tree; its pkg-config file drags in unresolvable HDF5/MPI flags, so use the
# headers and link lz4 only.
find_path(FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)

# ---------------------------------------------------------------------------
# Core library: everything but the command-line front end.
# ---------------------------------------------------------------------------
file(GLOB_RECURSE VDB_PHOTON_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER VDB_PHOTON_CORE_SOURCES EXCLUDE REGEX ".*/src/cli/.*")
add_library(vdbphoton_core STATIC ${VDB_PHOTON_CORE_SOURCES})
target_include_directories(vdbphoton_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src
                           ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(vdbphoton_core SYSTEM PUBLIC ${FLANN_INCLUDE_DIR})
target_link_libraries(vdbphoton_core PUBLIC
  OpenVDB::openvdb embree assimp::assimp OpenEXR::OpenEXR TBB::tbb nlohmann_json::nlohmann_json
  PkgConfig::OCIO PNG::PNG ZLIB::ZLIB ${LZ4_LIBRARY})
# OpenVDB's Grid and Tree classes are instantiated once (src/io/vdb_templates_*.cpp); this
# header's `extern template` declarations, precompiled once and included first in the files that
# use OpenVDB (cmake/VdbpOpenVdbPch.cmake: vdbp_openvdb_pch), keep each file from compiling them
# again. CMAKE_DISABLE_PRECOMPILE_HEADERS=ON builds the same program, slower.
include(cmake/VdbpOpenVdbPch.cmake)
target_precompile_headers(vdbphoton_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/io/vdb_templates.h)
vdbp_pch_only_where_openvdb(vdbphoton_core)
configure_file(src/core/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/core/version_config.h @ONLY)

file(GLOB VDB_PHOTON_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(vdb_photon ${VDB_PHOTON_CLI_SOURCES})
target_link_libraries(vdb_photon PRIVATE vdbphoton_core)
vdbp_openvdb_pch(vdb_photon)
# Debian's CLI11 (2.1) is header-only and compiling what one file uses of it takes 10–19 s, so
# the files that include <CLI/CLI.hpp> are compiled as one (a unity group; the others one by one).
set_target_properties(vdb_photon PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
foreach(source IN LISTS VDB_PHOTON_CLI_SOURCES)
  file(STRINGS "${source}" uses_cli11 REGEX "^#include <CLI/CLI.hpp>")
  if(uses_cli11)
    set_source_files_properties("${source}" PROPERTIES UNITY_GROUP cli11)
  endif()
endforeach()
if(TARGET CLI11::CLI11)
  target_link_libraries(vdb_photon PRIVATE CLI11::CLI11)
endif()

# ---------------------------------------------------------------------------
# Tools and tests
# ---------------------------------------------------------------------------
if(VDB_PHOTON_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(VDB_PHOTON_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VDB_PHOTON_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

install(TARGETS vdb_photon RUNTIME DESTINATION bin)
install(FILES README.md DESTINATION share/doc/vdb_photon)
install(DIRECTORY docs/ DESTINATION share/doc/vdb_photon OPTIONAL)
# Bundled OpenColorIO config (docs/color.md): beside the binary in the build tree, under share/ when
# installed; color/color_manager.cpp looks in <exe_dir>/share/... and <exe_dir>/../share/...
configure_file(src/color/vdb_photon.ocio
               ${CMAKE_CURRENT_BINARY_DIR}/share/vdb_photon/ocio/config.ocio COPYONLY)
install(FILES src/color/vdb_photon.ocio DESTINATION share/vdb_photon/ocio RENAME config.ocio)
# The plots of `vdb_photon compare` (python3-matplotlib), found the same way as the OCIO config.
configure_file(tools/compare_plots.py ${CMAKE_CURRENT_BINARY_DIR}/share/vdb_photon/compare_plots.py COPYONLY)
install(PROGRAMS tools/compare_plots.py DESTINATION share/vdb_photon)
# The farm submission tool (docs/farm-slurm.md): bin/vdbp-farm finds its package in
# share/vdb_photon/pipeline and, by default, the vdb_photon beside it.
install(PROGRAMS pipeline/vdbp-farm DESTINATION bin)
install(DIRECTORY pipeline/vdbp_farm DESTINATION share/vdb_photon/pipeline
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(FILES pipeline/ci/slurm.conf.in DESTINATION share/vdb_photon/pipeline/ci)

# ---------------------------------------------------------------------------
# Debian package: `cd build && cpack -G DEB` (docs/farm-slurm.md). The runtime dependencies are
# found by dpkg-shlibdeps (dpkg-dev) from the binary's shared libraries, so the package depends
# on exactly the Debian libraries it was linked against.
# ---------------------------------------------------------------------------
set(CPACK_PACKAGE_NAME vdb-photon)  # Debian package names allow no '_'
set(CPACK_PACKAGE_VENDOR "vdb_photon")
set(CPACK_PACKAGE_CONTACT "vdb_photon maintainers <vdb-photon@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Volume photon mapping renderer for OpenVDB smoke and fire (Jensen & Christensen 1998)")
set(CPACK_PACKAGE_INSTALL_DIRECTORY vdb_photon)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3")  # pipeline/ (the Slurm submission tooling)
include(CPack)
