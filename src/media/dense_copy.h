// vdb_photon — a dense copy of a small float grid, for trilinear lookups without the tree.
//
// | parameter        | value                 | meaning                                           |
// |------------------|-----------------------|---------------------------------------------------|
// | kMaxBytes        | 128 MiB               | no copy of a grid whose leaf bounding box is more |
// | memory budget    | 1/16 of --max-memory  | ... or more than this for one volume's grids      |
// |                  | (128 MiB without one) | together (core/memory.h)                          |
//
// A render spends a third to a half of its time in density lookups (docs/performance.md,
// "Profile"): OpenVDB's accessor finds the leaf that holds a trilinear stencil, and a stencil
// across leaves (a third of them) takes eight accessor probes. Simulation caches are small next
// to the memory of a render node (a Blender smoke frame: 62k active voxels in a box of 0.5M), so
// GridMedium keeps a dense copy (openvdb::tools::Dense, filled by tools::copyToDense) of every
// grid whose box fits the limits above and reads the eight values from it. The values and the
// interpolation (media/trilinear.h) are the tree lookup's, so every image is bit for bit the
// same with or without the copy; a stencil outside the box falls back to the tree.
#pragma once

#include "core/math.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>

#include <cstdint>
#include <memory>

namespace vdbp {

struct Stencil;

class DenseCopy {
public:
    static constexpr uint64_t kMaxBytes = uint64_t(128) << 20;

    /// The copy of `grid`'s leaf bounding box (leaves and active tiles, one voxel of margin), or
    /// null when the grid is empty or the box is over kMaxBytes or `budgetBytes`.
    static std::unique_ptr<DenseCopy> build(const openvdb::FloatGrid &grid, uint64_t budgetBytes);

    /// Trilinear value at index-space position `idx` into `out`; false (out untouched) when the
    /// 2×2×2 stencil is not inside the copy.
    bool sample(const Vec3 &idx, double &out) const;
    /// The stencil of that lookup (media/trilinear.h); false (s untouched) as for sample().
    bool stencil(const Vec3 &idx, Stencil &s) const;

    /// The least value over the voxels [lo, hi] (inclusive) into `out`, 0 as soon as one is not
    /// positive (or is NaN); false (out untouched) when they are not all inside the copy. The
    /// tree's values, read without its accessor: building the minorants (media.cpp) reads every
    /// voxel of the volume once.
    bool minPositive(const int64_t lo[3], const int64_t hi[3], float &out) const;

    uint64_t bytes() const { return uint64_t(dense_.valueCount()) * sizeof(float); }
    const openvdb::CoordBBox &box() const { return dense_.bbox(); }

private:
    explicit DenseCopy(const openvdb::CoordBBox &box) : dense_(box) {}

    openvdb::tools::Dense<float, openvdb::tools::LayoutZYX> dense_;  ///< z fastest, like a leaf
    double lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0};  ///< floor(idx) must lie in [lo, hi]
};

}  // namespace vdbp
