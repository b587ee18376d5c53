// vdb_photon — grid statistics (see grid_stats.h).
#include "compare/grid_stats.h"

#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace vdbp {

namespace {

/// Running min / max / sum of magnitudes and the voxel count behind them.
struct Accum {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
    uint64_t count = 0, nonFinite = 0;
    void add(double v, uint64_t n) {
        if (!std::isfinite(v)) {  // NaN, ±Inf: counted, left out of the statistics
            nonFinite += n;
            return;
        }
        lo = std::min(lo, v), hi = std::max(hi, v);
        sum += v * double(n);
        count += n;
    }
    void add(const Accum &o) {
        lo = std::min(lo, o.lo), hi = std::max(hi, o.hi);
        sum += o.sum;
        count += o.count;
        nonFinite += o.nonFinite;
    }
};

/// The value statistics of a numeric grid (used through GridBase::apply).
struct ValueStats {
    GridStats &out;

    template <class GridT>
    void operator()(const GridT &grid) const {
        using TreeT = typename GridT::TreeType;
        using V = typename GridT::ValueType;
        constexpr bool kScalar = std::is_floating_point_v<V>;
        constexpr bool kVector =
            openvdb::VecTraits<V>::IsVec && openvdb::VecTraits<V>::Size == 3 &&
            std::is_floating_point_v<typename openvdb::VecTraits<V>::ElementType>;
        if constexpr (kScalar || kVector) {
            out.numeric = true;
            out.vector = kVector;

            // Step 1: leaves in parallel, one partial each (added in leaf order below).
            openvdb::tree::LeafManager<const TreeT> leaves(grid.tree());
            std::vector<Accum> parts(leaves.leafCount());
            leaves.foreach ([&](const typename TreeT::LeafNodeType &leaf, size_t i) {
                for (auto it = leaf.cbeginValueOn(); it; ++it) parts[i].add(magnitudeOf(*it), 1);
            });
            Accum all;
            for (const Accum &p : parts) all.add(p);

            // Step 2: active tiles above the leaves.
            auto tile = grid.tree().cbeginValueOn();
            tile.setMaxDepth(TreeT::ValueOnCIter::LEAF_DEPTH - 1);
            for (; tile; ++tile) all.add(magnitudeOf(*tile), tile.getVoxelCount());

            out.nonFinite = all.nonFinite;
            if (all.count > 0) {
                out.min = all.lo, out.max = all.hi, out.mean = all.sum / double(all.count);
                if constexpr (kScalar) {
                    out.sum = all.sum;
                    // A level set holds distances: their sum is no amount of anything.
                    if (grid.getGridClass() != openvdb::GRID_LEVEL_SET)
                        out.mass = all.sum * out.voxelVolume;
                }
            }
        }
    }
};

}  // namespace

GridStats computeGridStats(const openvdb::GridBase &grid) {
    GridStats s;
    s.present = true;
    s.type = grid.valueType();
    s.gridClass = openvdb::GridBase::gridClassToString(grid.getGridClass());
    s.savedAsHalf = grid.saveFloatAsHalf();
    const openvdb::Vec3d vs = grid.voxelSize();
    s.voxelSize = {vs.x(), vs.y(), vs.z()};
    s.voxelVolume = grid.transform().voxelVolume();
    const openvdb::math::MapBase::ConstPtr map = grid.transform().baseMap();
    if (map->isLinear()) {
        const openvdb::Mat4d m = map->getAffineMap()->getMat4();  // row vectors: p' = p · m
        std::array<double, 16> cols{};
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) cols[size_t(r * 4 + c)] = m(c, r);
        s.indexToWorld = cols;
    }
    s.activeVoxels = grid.activeVoxelCount();
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (!box.empty() && s.activeVoxels > 0) {
        s.indexMin = {box.min().x(), box.min().y(), box.min().z()};
        s.indexMax = {box.max().x(), box.max().y(), box.max().z()};
        const openvdb::BBoxd cells(box.min().asVec3d() - 0.5, box.max().asVec3d() + 0.5);
        const openvdb::BBoxd world = grid.transform().indexToWorld(cells);
        s.worldMin = {world.min().x(), world.min().y(), world.min().z()};
        s.worldMax = {world.max().x(), world.max().y(), world.max().z()};
    }
    grid.apply<openvdb::GridTypes>(ValueStats{s});
    return s;
}

}  // namespace vdbp
