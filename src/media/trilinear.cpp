#include "media/trilinear.h"

#include <openvdb/tools/Interpolation.h>

namespace vdbp {

double sampleTree(openvdb::FloatGrid::ConstAccessor &acc, const Vec3 &idx) {
    using Leaf = openvdb::FloatTree::LeafNodeType;
    const openvdb::Vec3i i = openvdb::tools::local_util::floorVec3(idx);
    const openvdb::Coord ijk(i.x(), i.y(), i.z());
    const double u = idx[0] - double(i.x()), v = idx[1] - double(i.y()), w = idx[2] - double(i.z());
    float c[2][2][2];
    constexpr int kMask = int(Leaf::DIM) - 1;
    if ((ijk.x() & kMask) == kMask || (ijk.y() & kMask) == kMask || (ijk.z() & kMask) == kMask) {
        for (int x = 0; x < 2; ++x)
            for (int y = 0; y < 2; ++y)
                for (int z = 0; z < 2; ++z) c[x][y][z] = acc.getValue(ijk.offsetBy(x, y, z));
        return trilinear(c, u, v, w);
    }
    const auto *leaf = acc.probeConstLeaf(ijk);
    if (!leaf) return double(acc.getValue(ijk));
    const float *p = leaf->buffer().data() + Leaf::coordToOffset(ijk);
    constexpr openvdb::Index dx = 1u << (2 * Leaf::LOG2DIM), dy = 1u << Leaf::LOG2DIM;
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y)
            for (int z = 0; z < 2; ++z) c[x][y][z] = p[x * dx + y * dy + z];
    return trilinear(c, u, v, w);
}

}  // namespace vdbp
