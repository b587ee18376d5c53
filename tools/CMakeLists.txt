# vdb_photon tools.
#
#   vdb_photon_make_samples OUTDIR   writes the procedural sample volumes (cloud.vdb, fireball.vdb)
#   make samples / cmake --build build --target samples
#                                    regenerates them into vdb_samples/ (they are committed, so a
#                                    normal build never needs this)

# The generator needs OpenVDB only, so it builds even when the renderer's library does not.
add_executable(vdb_photon_make_samples make_samples.cpp)
target_link_libraries(vdb_photon_make_samples PRIVATE OpenVDB::openvdb TBB::tbb)

add_custom_target(samples
  COMMAND vdb_photon_make_samples ${PROJECT_SOURCE_DIR}/vdb_samples
  DEPENDS vdb_photon_make_samples
  COMMENT "Regenerating vdb_samples/cloud.vdb and vdb_samples/fireball.vdb"
  VERBATIM)
