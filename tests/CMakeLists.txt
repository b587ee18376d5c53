# vdb_photon tests: every tests/**/*.cpp goes into one gtest executable, discovered by CTest.
#
# Compile definitions a test can use:
#   VDBP_SOURCE_DIR  the source tree (samples in vdb_samples/, scenes, reference images)
#   VDBP_SHARED_DIR  read-only real caches (../shared); tests must GTEST_SKIP when it is absent
#   VDBP_BINARY      the vdb_photon command-line binary, for end-to-end tests
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB_RECURSE VDB_PHOTON_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

add_executable(vdb_photon_tests ${VDB_PHOTON_TEST_SOURCES})
target_link_libraries(vdb_photon_tests PRIVATE vdbphoton_core GTest::gtest_main)
target_include_directories(vdb_photon_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The core's precompiled header (OpenVDB's grid classes compiled once, see ../CMakeLists.txt).
vdbp_openvdb_pch(vdb_photon_tests)
target_compile_definitions(vdb_photon_tests PRIVATE
  VDBP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  VDBP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  VDBP_BINARY="$<TARGET_FILE:vdb_photon>")
# End-to-end tests run the CLI, so build it whenever the tests are built.
add_dependencies(vdb_photon_tests vdb_photon)

gtest_discover_tests(vdb_photon_tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  DISCOVERY_TIMEOUT 60)

# `cmake --install` into a temporary prefix, then render from there with a clean environment
# (tests/install/install_test.sh). The Debian package is checked by `make deb-test`.
add_test(NAME install_prefix
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_prefix PROPERTIES TIMEOUT 120 LABELS install)

# pipeline/ (the Slurm submission tooling): Python unit tests against stand-ins for sbatch,
# scontrol and vdb_photon. The real Slurm run is `make slurm-test` (pipeline/ci/slurm_test.sh).
find_program(VDBP_PYTHON3 python3)
if(VDBP_PYTHON3)
  add_test(NAME pipeline_unit
           COMMAND ${VDBP_PYTHON3} -m unittest discover -s tests -t .
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/pipeline)
  set_tests_properties(pipeline_unit PROPERTIES TIMEOUT 60 LABELS pipeline)
  # Every --flag README.md and docs/ name is one a command, script or tool takes
  # (tests/docs/check_flags.py).
  add_test(NAME docs_flags_exist
           COMMAND ${VDBP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_flags.py ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs_flags_exist PROPERTIES TIMEOUT 60 LABELS docs)
  # No source folder includes a layer above it (tests/code/check_layers.py lists the order).
  add_test(NAME code_layers
           COMMAND ${VDBP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/code/check_layers.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(code_layers PROPERTIES TIMEOUT 60 LABELS docs)
endif()
