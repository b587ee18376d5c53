# vdb_photon tools.
#
#   vdb_photon_make_samples OUTDIR   writes the procedural sample volumes (cloud.vdb, fireball.vdb)
#   make samples / cmake --build build --target samples
#                                    regenerates them into vdb_samples/ (they are committed, so a
#                                    normal build never needs this)

add_executable(vdb_photon_make_samples make_samples.cpp)
# The generator uses OpenVDB only, but links the core for OpenVDB's grid classes compiled once
# (src/io/vdb_templates.h): compiling them itself took 25–51 s, the slowest file of the build.
target_link_libraries(vdb_photon_make_samples PRIVATE vdbphoton_core OpenVDB::openvdb TBB::tbb)
vdbp_openvdb_pch(vdb_photon_make_samples)

add_custom_target(samples
  COMMAND vdb_photon_make_samples ${PROJECT_SOURCE_DIR}/vdb_samples
  DEPENDS vdb_photon_make_samples
  COMMENT "Regenerating vdb_samples/cloud.vdb and vdb_samples/fireball.vdb"
  VERBATIM)

# vdb_photon_bench_micro: Google Benchmark micro-benchmarks of the hot pieces (density lookups,
# transmittance, free flight, photon tracing, the FLANN kd-tree, k-NN and the radiance estimate,
# Li per camera ray); docs/performance.md has a run and how to read it. Google Benchmark comes
# from Debian's libbenchmark-dev (scripts/install-deps.sh). It reuses the test scenes' helpers.
# bench_micro.cpp has the media, photon-tracing and Li benchmarks and main();
# bench_micro_photons.cpp the photon map's (build, memory, k-NN, estimate); bench_micro_scenes.h
# what they share.
find_package(benchmark CONFIG QUIET)
if(benchmark_FOUND)
  add_executable(vdb_photon_bench_micro bench_micro.cpp bench_micro_photons.cpp
                 ${PROJECT_SOURCE_DIR}/tests/support/test_scenes.cpp)
  target_include_directories(vdb_photon_bench_micro PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(vdb_photon_bench_micro PRIVATE vdbphoton_core benchmark::benchmark)
  target_compile_definitions(vdb_photon_bench_micro PRIVATE VDBP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  vdbp_openvdb_pch(vdb_photon_bench_micro)

  # CTest runs every benchmark once, briefly, on the small sizes, so the binary cannot rot. It
  # checks that they run, never how fast. (This directory is added before the top level calls
  # enable_testing(), so enable it here too.)
  if(VDB_PHOTON_BUILD_TESTS)
    enable_testing()
    add_test(NAME bench_micro_smoke
             COMMAND vdb_photon_bench_micro --benchmark_min_time=0.001
                     --benchmark_filter=-photons:1000000
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench_micro_smoke PROPERTIES TIMEOUT 300 LABELS bench)
  endif()
else()
  message(STATUS "Google Benchmark not found (Debian: libbenchmark-dev): "
                 "vdb_photon_bench_micro is not built")
endif()

# vdb_photon_exr_to_pfm: EXR (ours, Cycles', Mitsuba's) to PFM for the time-against-error
# benchmark tools/bench_error.py (Debian 12 has no Python OpenEXR binding).
add_executable(vdb_photon_exr_to_pfm exr_to_pfm.cpp)
target_link_libraries(vdb_photon_exr_to_pfm PRIVATE OpenEXR::OpenEXR Imath::Imath nlohmann_json::nlohmann_json)

# vdb_photon_vdb_to_vol: one float grid as a dense Mitsuba 3 .vol (the benchmark's Mitsuba peer).
add_executable(vdb_photon_vdb_to_vol vdb_to_vol.cpp)
# vdbphoton_core for OpenVDB's grid classes compiled once (src/io/vdb_templates.h)
target_link_libraries(vdb_photon_vdb_to_vol PRIVATE vdbphoton_core OpenVDB::openvdb TBB::tbb)
vdbp_openvdb_pch(vdb_photon_vdb_to_vol)

# The time-against-error benchmark in its small configuration (tools/bench_error.py --config ci:
# the cloud sample at 32x24, our two integrators, no peers; ~5 s), so that it cannot rot. It
# checks that the CSV and the plot are written and every error is finite, never a time. Debian's
# python3 (with python3-numpy and python3-matplotlib from scripts/install-deps.sh) runs it.
if(VDB_PHOTON_BUILD_TESTS)
  find_program(VDBP_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(VDBP_DEBIAN_PYTHON3)
    enable_testing()
    add_test(NAME bench_error_smoke
             COMMAND ${VDBP_DEBIAN_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/bench_error.py --config ci
                     --build ${CMAKE_BINARY_DIR} --out ${CMAKE_BINARY_DIR}/bench-ci
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench_error_smoke PROPERTIES TIMEOUT 120 LABELS bench)
    # The light x medium matrix in its smallest form (tools/bench_matrix.py: the sample cloud
    # under a spot light at 12x12, a 64-spp reference, path runs at 4 and 16 spp; ~10 s): the
    # CSV, the table and the summary are written and every error finite; never a time's value.
    add_test(NAME bench_matrix_smoke
             COMMAND ${VDBP_DEBIAN_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/bench_matrix.py
                     --media cloud --lights spot --resolution 12 12 --ref-spp 64 --path-spp 4,16
                     --build ${CMAKE_BINARY_DIR} --out ${CMAKE_BINARY_DIR}/bench-matrix-ci
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench_matrix_smoke PROPERTIES TIMEOUT 120 LABELS bench)
    # The peers' translation rules (tools/test_bench_peers.py: which scenes Cycles and Mitsuba
    # may build, the spot light's cosines); needs no peer installed.
    add_test(NAME bench_peers_rules
             COMMAND ${VDBP_DEBIAN_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/test_bench_peers.py
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench_peers_rules PROPERTIES TIMEOUT 60 LABELS bench)
    # The scaling benchmark in its tiny configuration (tools/bench_scaling.py --config ci: the
    # cloud at 32x24 and smaller, 10k-20k photons, threads 1 and 2; ~2 s): it checks that the
    # CSV is well-formed, every time, memory and count finite, and the 1- and 2-thread images bit
    # for bit equal; never a time's value.
    add_test(NAME bench_scaling_smoke
             COMMAND ${VDBP_DEBIAN_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/bench_scaling.py --config ci
                     --build ${CMAKE_BINARY_DIR} --out ${CMAKE_BINARY_DIR}/bench-scaling-ci
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench_scaling_smoke PROPERTIES TIMEOUT 120 LABELS bench)
    # --integrator single against OpenVDB's vdb_render (tools/bench_single.py --config ci: the
    # cloud at 48x36, one round, ~2 s). Exit 77, a skip, when vdb_render (Debian
    # libopenvdb-tools, tools/bench_setup.sh) is not installed.
    add_test(NAME bench_single_smoke
             COMMAND ${VDBP_DEBIAN_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/bench_single.py --config ci
                     --build ${CMAKE_BINARY_DIR} --out ${CMAKE_BINARY_DIR}/bench-single-ci
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench_single_smoke PROPERTIES TIMEOUT 60 LABELS bench SKIP_RETURN_CODE 77)
  endif()
endif()
