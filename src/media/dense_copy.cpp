#include "media/dense_copy.h"

#include "media/trilinear.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>

namespace vdbp {

std::unique_ptr<DenseCopy> DenseCopy::build(const openvdb::FloatGrid &grid, uint64_t budgetBytes) {
    openvdb::CoordBBox box;
    if (!grid.tree().evalLeafBoundingBox(box) || box.empty()) return nullptr;
    constexpr int kEdge = std::numeric_limits<int>::max() - 2;
    for (int a = 0; a < 3; ++a)
        if (box.min()[a] < -kEdge || box.max()[a] > kEdge) return nullptr;  // no room to grow
    box.expand(1);  // stencils at the edge read the background just outside
    // The size in double from the corners: a box across the index range overflows the int32
    // of CoordBBox::dim() and the 64 bits of volume().
    double bytes = sizeof(float);
    for (int a = 0; a < 3; ++a) bytes *= double(box.max()[a]) - double(box.min()[a]) + 1.0;
    if (!(bytes <= double(kMaxBytes)) || !(bytes <= double(budgetBytes))) return nullptr;
    std::unique_ptr<DenseCopy> d;
    try {
        d.reset(new DenseCopy(box));
    } catch (const std::bad_alloc &) {
        return nullptr;  // the tree will do
    }
    // Every voxel of the box: leaves copy their buffers, nodes and the root their tiles and the
    // background where they have no child.
    openvdb::tools::copyToDense(grid, d->dense_);
    for (int a = 0; a < 3; ++a) {
        d->lo_[a] = double(box.min()[a]);
        d->hi_[a] = double(box.max()[a]) - 1.0;  // floor(idx) + 1 must be inside too
    }
    return d;
}

namespace {

/// The offset of voxel floor(idx) in the copy's buffer, and the fractions idx − floor(idx);
/// false when the 2×2×2 stencil there is not inside [lo, hi + 1]. Range first (also rules out
/// NaN and values an int64 cannot hold), then std::floor's exact value by truncation
/// (std::floor itself is a library call without SSE4.1).
inline bool locate(const Vec3 &idx, const double (&lo)[3], const double (&hi)[3],
                   const openvdb::Coord &min, size_t xs, size_t ys, size_t &offset, double (&f)[3]) {
    if (!(idx[0] >= lo[0] && idx[0] < hi[0] + 1.0 && idx[1] >= lo[1] && idx[1] < hi[1] + 1.0 &&
          idx[2] >= lo[2] && idx[2] < hi[2] + 1.0))
        return false;
    auto floorOf = [](double x) {
        const double t = double(int64_t(x));
        return t > x ? t - 1.0 : t;
    };
    const double fx = floorOf(idx[0]), fy = floorOf(idx[1]), fz = floorOf(idx[2]);
    offset = size_t(int64_t(fx) - min.x()) * xs + size_t(int64_t(fy) - min.y()) * ys +
             size_t(int64_t(fz) - min.z());
    f[0] = idx[0] - fx;
    f[1] = idx[1] - fy;
    f[2] = idx[2] - fz;
    return true;
}

}  // namespace

bool DenseCopy::sample(const Vec3 &idx, double &out) const {
    // The same floor, fractions, eight values and interpolation as sampleTree() on the tree, so
    // the result is bit for bit the tree's.
    const size_t xs = dense_.xStride(), ys = dense_.yStride();
    size_t o;
    double f[3];
    if (!locate(idx, lo_, hi_, dense_.bbox().min(), xs, ys, o, f)) return false;
    const float *v = dense_.data() + o;
    const float c[2][2][2] = {{{v[0], v[1]}, {v[ys], v[ys + 1]}},
                              {{v[xs], v[xs + 1]}, {v[xs + ys], v[xs + ys + 1]}}};
    out = trilinear(c, f[0], f[1], f[2]);
    return true;
}

bool DenseCopy::stencil(const Vec3 &idx, Stencil &s) const {
    const size_t xs = dense_.xStride(), ys = dense_.yStride();
    size_t o;
    double f[3];
    if (!locate(idx, lo_, hi_, dense_.bbox().min(), xs, ys, o, f)) return false;
    const float *v = dense_.data() + o;
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y)
            for (int z = 0; z < 2; ++z) s.c[x][y][z] = v[size_t(x) * xs + size_t(y) * ys + size_t(z)];
    s.u = f[0];
    s.v = f[1];
    s.w = f[2];
    s.uniform = false;
    return true;
}

bool DenseCopy::minPositive(const int64_t lo[3], const int64_t hi[3], float &out) const {
    const openvdb::Coord &m = dense_.bbox().min(), &M = dense_.bbox().max();
    for (int a = 0; a < 3; ++a)
        if (!(lo[a] <= hi[a] && lo[a] >= m[a] && hi[a] <= M[a])) return false;
    const size_t xs = dense_.xStride(), ys = dense_.yStride();
    float least = std::numeric_limits<float>::max();
    for (int64_t x = lo[0]; x <= hi[0]; ++x)
        for (int64_t y = lo[1]; y <= hi[1]; ++y) {
            const float *row = dense_.data() + size_t(x - m.x()) * xs + size_t(y - m.y()) * ys;
            for (int64_t z = lo[2] - m.z(); z <= hi[2] - m.z(); ++z) {
                const float v = row[z];
                if (!(v > 0.0f)) {
                    out = 0.0f;
                    return true;
                }
                least = std::min(least, v);
            }
        }
    out = least;
    return true;
}

}  // namespace vdbp
