// vdb_photon — the difference of two grids for `vdb_photon compare` (see compare.h).
#pragma once

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

#include "compare/compare.h"

namespace vdbp {

/// @brief B − A over the union of the active voxels of A and B: mean |B − A| (L1), RMS, the
/// largest |B − A| and where it is (world position of the voxel centre, A's index space).
///
/// - Types: float and double scalars are compared with each other (B converted to A's type),
///   likewise vec3s and vec3d (|B − A| is the length of the vector difference). Any other pair
///   is not compared (`compared` false) and a note says why.
/// - Transforms: when B's index-to-world transform differs from A's, B is first resampled onto
///   A's index space (openvdb::tools::resampleToMatch with a box filter; level sets are rebuilt)
///   and a note says so.
/// - Inactive voxels read the grid's background. Active tiles count every voxel they cover.
/// - Deterministic: per-leaf partial sums added in leaf order; ties for the maximum go to the
///   first voxel in that order.
/// @param notes receives one line per thing the caller should know (resampled, type converted).
GridDiff diffGrids(const openvdb::GridBase::ConstPtr &a, const openvdb::GridBase::ConstPtr &b,
                   std::vector<std::string> &notes);

}  // namespace vdbp
