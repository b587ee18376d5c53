// vdb_photon — grid differences (see grid_diff.h).
#include "compare/grid_diff.h"

#include <openvdb/tools/GridTransformer.h>
#include <openvdb/tree/LeafManager.h>

#include <cmath>
#include <vector>

#include "compare/grid_stats.h"

namespace vdbp {

namespace {

/// |b − a| in double precision, for scalars and vectors.
template <class V>
double differenceOf(const V &a, const V &b) {
    if constexpr (openvdb::VecTraits<V>::IsVec)
        return (openvdb::Vec3d(b) - openvdb::Vec3d(a)).length();
    else
        return std::abs(double(b) - double(a));
}

/// What one leaf of the union contributes.
struct LeafPart {
    double l1 = 0, l2 = 0, maxAbs = -1, maxA = 0, maxB = 0;
    openvdb::Coord maxAt;
    uint64_t voxels = 0, differing = 0, nonFinite = 0;
};

/// B − A for two grids of one type; B already converted to A's type.
template <class GridT>
GridDiff diffSameType(const GridT &a, const GridT &b, std::vector<std::string> &notes) {
    GridDiff d;
    d.compared = true;

    // Step 1: B on A's index space.
    const GridT *onA = &b;
    typename GridT::Ptr resampled;
    if (a.transform() != b.transform()) {
        resampled = GridT::create(b.background());
        resampled->setTransform(a.transform().copy());
        resampled->setGridClass(b.getGridClass());
        openvdb::tools::resampleToMatch<openvdb::tools::BoxSampler>(b, *resampled);
        onA = resampled.get();
        d.resampled = true;
        notes.push_back("transforms differ: B resampled onto A's index space (box filter)");
    }

    // Step 2: the union of the active voxels, tiles made voxels.
    openvdb::MaskGrid mask(false);
    mask.tree().topologyUnion(a.tree());
    mask.tree().topologyUnion(onA->tree());
    mask.tree().voxelizeActiveTiles();

    // Step 3: one partial per leaf of the union, in parallel.
    openvdb::tree::LeafManager<const openvdb::MaskTree> leaves(mask.tree());
    std::vector<LeafPart> parts(leaves.leafCount());
    leaves.foreach ([&](const openvdb::MaskTree::LeafNodeType &leaf, size_t i) {
        auto accA = a.getConstAccessor();
        auto accB = onA->getConstAccessor();
        LeafPart &p = parts[i];
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            const openvdb::Coord ijk = it.getCoord();
            const auto va = accA.getValue(ijk), vb = accB.getValue(ijk);
            const double e = differenceOf(va, vb);
            ++p.voxels;
            if (!std::isfinite(e)) {
                ++p.nonFinite;
                continue;
            }
            p.l1 += e;
            p.l2 += e * e;
            if (e > 0) ++p.differing;
            if (e > p.maxAbs)
                p.maxAbs = e, p.maxAt = ijk, p.maxA = magnitudeOf(va), p.maxB = magnitudeOf(vb);
        }
    });

    // Step 4: add them in leaf order.
    LeafPart all;
    for (const LeafPart &p : parts) {
        all.voxels += p.voxels, all.differing += p.differing, all.nonFinite += p.nonFinite;
        all.l1 += p.l1, all.l2 += p.l2;
        if (p.maxAbs > all.maxAbs)
            all.maxAbs = p.maxAbs, all.maxAt = p.maxAt, all.maxA = p.maxA, all.maxB = p.maxB;
    }
    d.unionVoxels = all.voxels;
    d.differingVoxels = all.differing;
    d.nonFiniteVoxels = all.nonFinite;
    const uint64_t finite = all.voxels - all.nonFinite;
    if (d.nonFiniteVoxels > 0)
        notes.push_back(std::to_string(d.nonFiniteVoxels) +
                        " voxels where A or B is NaN or infinite: left out of L1, RMS and max");
    if (finite > 0) {
        d.l1 = all.l1 / double(finite);
        d.rms = std::sqrt(all.l2 / double(finite));
        d.maxAbs = all.maxAbs;
    }
    if (d.maxAbs > 0) {
        const openvdb::Vec3d w = a.transform().indexToWorld(all.maxAt);
        d.maxAt = Vec3d3{w.x(), w.y(), w.z()};
        d.maxAtIndex = std::array<int, 3>{all.maxAt.x(), all.maxAt.y(), all.maxAt.z()};
        d.maxValueA = all.maxA, d.maxValueB = all.maxB;
    }
    return d;
}

/// @p src as a grid of type GridT (value-converting copy; transform, class and metadata kept).
template <class GridT, class SrcT>
typename GridT::Ptr convertedCopy(const SrcT &src) {
    auto tree = std::make_shared<typename GridT::TreeType>(src.tree());
    auto grid = GridT::create(tree);
    grid->setTransform(src.transform().copy());
    for (auto meta = src.beginMeta(); meta != src.endMeta(); ++meta)
        grid->insertMeta(meta->first, *meta->second);
    return grid;
}

/// B as GridT when it is GridT or @p OtherT (converted, with a note); null otherwise.
template <class GridT, class OtherT>
typename GridT::ConstPtr asTypeOf(const openvdb::GridBase::ConstPtr &b,
                                  std::vector<std::string> &notes) {
    if (auto same = openvdb::GridBase::constGrid<GridT>(b)) return same;
    if (auto other = openvdb::GridBase::constGrid<OtherT>(b)) {
        notes.push_back("B holds " + b->valueType() + " values: converted to " +
                        std::string(openvdb::typeNameAsString<typename GridT::ValueType>()) +
                        " to compare");
        return convertedCopy<GridT>(*other);
    }
    return nullptr;
}

template <class GridT, class OtherT>
GridDiff diffAs(const GridT &a, const openvdb::GridBase::ConstPtr &b,
                std::vector<std::string> &notes) {
    if (auto bb = asTypeOf<GridT, OtherT>(b, notes)) return diffSameType(a, *bb, notes);
    notes.push_back("types differ (A " + a.valueType() + ", B " + b->valueType() +
                    "): not compared");
    return GridDiff{};
}

}  // namespace

GridDiff diffGrids(const openvdb::GridBase::ConstPtr &a, const openvdb::GridBase::ConstPtr &b,
                   std::vector<std::string> &notes) {
    using openvdb::GridBase;
    if (auto f = GridBase::constGrid<openvdb::FloatGrid>(a))
        return diffAs<openvdb::FloatGrid, openvdb::DoubleGrid>(*f, b, notes);
    if (auto d = GridBase::constGrid<openvdb::DoubleGrid>(a))
        return diffAs<openvdb::DoubleGrid, openvdb::FloatGrid>(*d, b, notes);
    if (auto v = GridBase::constGrid<openvdb::Vec3SGrid>(a))
        return diffAs<openvdb::Vec3SGrid, openvdb::Vec3DGrid>(*v, b, notes);
    if (auto v = GridBase::constGrid<openvdb::Vec3DGrid>(a))
        return diffAs<openvdb::Vec3DGrid, openvdb::Vec3SGrid>(*v, b, notes);
    notes.push_back(a->valueType() +
                    " values are not compared (float, double, vec3s and vec3d are)");
    return GridDiff{};
}

}  // namespace vdbp
