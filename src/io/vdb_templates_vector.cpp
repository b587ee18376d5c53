// vdb_photon — OpenVDB's Grid and Tree for vec3s and vec3d trees, instantiated once (see
// vdb_templates.h and vdb_templates_scalar.cpp).
#include "io/vdb_templates.h"

VDBP_INSTANTIATE_VDB_TREE(openvdb::Vec3STree)
VDBP_INSTANTIATE_VDB_TREE(openvdb::Vec3DTree)
