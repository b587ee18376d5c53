// vdb_photon — statistics of one grid for `vdb_photon compare` (see compare.h).
#pragma once

#include <openvdb/openvdb.h>

#include "compare/compare.h"

namespace vdbp {

/// @brief Type, class, transform, active voxels and box, min / max / mean of the active values
/// (magnitudes for vec3 grids) and, for scalars, Σ values and mass = Σ × voxel volume.
/// Active tiles count as every voxel they cover. Types other than float, double, vec3s and
/// vec3d get only their type, class, transform and active box (`numeric` false).
/// Deterministic: partial sums per leaf, added in leaf order.
GridStats computeGridStats(const openvdb::GridBase &grid);

/// The magnitude of a value: itself for a scalar, the length for a vector.
template <class T>
double magnitudeOf(const T &v) {
    if constexpr (openvdb::VecTraits<T>::IsVec)
        return double(v.length());
    else
        return double(v);
}

}  // namespace vdbp
