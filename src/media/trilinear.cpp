#include "media/trilinear.h"

#include <openvdb/tools/Interpolation.h>

namespace vdbp {

void treeStencil(openvdb::FloatGrid::ConstAccessor &acc, const Vec3 &idx, Stencil &s) {
    using Leaf = openvdb::FloatTree::LeafNodeType;
    const openvdb::Vec3i i = openvdb::tools::local_util::floorVec3(idx);
    const openvdb::Coord ijk(i.x(), i.y(), i.z());
    s.u = idx[0] - double(i.x());
    s.v = idx[1] - double(i.y());
    s.w = idx[2] - double(i.z());
    s.uniform = false;
    constexpr int kMask = int(Leaf::DIM) - 1;
    if ((ijk.x() & kMask) == kMask || (ijk.y() & kMask) == kMask || (ijk.z() & kMask) == kMask) {
        for (int x = 0; x < 2; ++x)
            for (int y = 0; y < 2; ++y)
                for (int z = 0; z < 2; ++z) s.c[x][y][z] = acc.getValue(ijk.offsetBy(x, y, z));
        return;
    }
    const auto *leaf = acc.probeConstLeaf(ijk);
    if (!leaf) {
        s.c[0][0][0] = acc.getValue(ijk);
        s.uniform = true;
        return;
    }
    const float *p = leaf->buffer().data() + Leaf::coordToOffset(ijk);
    constexpr openvdb::Index dx = 1u << (2 * Leaf::LOG2DIM), dy = 1u << Leaf::LOG2DIM;
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y)
            for (int z = 0; z < 2; ++z) s.c[x][y][z] = p[x * dx + y * dy + z];
}

double sampleTree(openvdb::FloatGrid::ConstAccessor &acc, const Vec3 &idx) {
    Stencil s;
    treeStencil(acc, idx, s);
    return s.value();
}

}  // namespace vdbp
