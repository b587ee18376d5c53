// vdb_photon — OpenVDB's Grid and Tree for float, double and mask trees, instantiated once
// (see vdb_templates.h; the vector types are in vdb_templates_vector.cpp, so the two compile in
// parallel).
#include "io/vdb_templates.h"

VDBP_INSTANTIATE_VDB_TREE(openvdb::FloatTree)
VDBP_INSTANTIATE_VDB_TREE(openvdb::DoubleTree)
VDBP_INSTANTIATE_VDB_TREE(openvdb::MaskTree)
