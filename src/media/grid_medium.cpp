#include "media/grid_medium.h"

#include "color/blackbody.h"
#include "core/error.h"
#include "core/memory.h"
#include "media/trilinear.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Morphology.h>

#include <limits>

namespace vdbp {

Affine GridMedium::gridIndexToWorld(const openvdb::GridBase &grid, const std::string &where) {
    const openvdb::math::Transform &xf = grid.transform();
    if (!xf.isLinear())
        throw inputError(where, "grid '" + grid.getName() +
                                    "' has a non-linear (frustum) transform, which is not supported");
    // Probe the linear map: p = L·i + t.
    const Vec3 o = xf.indexToWorld(Vec3(0, 0, 0));
    Affine a;
    for (int c = 0; c < 3; ++c) {
        Vec3 e(0, 0, 0);
        e[c] = 1;
        const Vec3 col = xf.indexToWorld(e) - o;
        for (int r = 0; r < 3; ++r) a.m[r][c] = col[r];
    }
    for (int r = 0; r < 3; ++r) a.m[r][3] = o[r];
    return a;
}

GridMedium::GridMedium(const VolumeDesc &desc, openvdb::FloatGrid::ConstPtr density,
                       openvdb::FloatGrid::ConstPtr emission, openvdb::FloatGrid::ConstPtr mask,
                       std::shared_ptr<const BlackbodyTable> blackbodyTable)
    : name_(desc.fileKey + ":" + desc.densityGrid), density_(std::move(density)),
      emission_(std::move(emission)), mask_(emission_ ? std::move(mask) : nullptr), densityScale_(desc.densityScale), g_(desc.phaseG),
      emissionDesc_(desc.emission), blackbody_(std::move(blackbodyTable)) {
    // Compose the scene transform after the grid's own index-to-world map.
    Affine scene;
    if (desc.transform) scene = Affine::fromRowMajor4x4(*desc.transform);
    if (std::abs(scene.determinant()) < 1e-300)
        throw inputError(desc.keyPath + ".transform", "matrix is not invertible");
    indexToWorld_ = scene.compose(gridIndexToWorld(*density_, desc.fileKey));
    if (std::abs(indexToWorld_.determinant()) < 1e-300)
        throw inputError(desc.fileKey, "grid '" + desc.densityGrid + "' has a singular transform");
    worldToIndex_ = indexToWorld_.inverse();
    if (emission_) {
        emissionIndexToWorld_ = scene.compose(gridIndexToWorld(*emission_, desc.fileKey));
        emissionWorldToIndex_ = emissionIndexToWorld_.inverse();
    }
    if (mask_) maskWorldToIndex_ = scene.compose(gridIndexToWorld(*mask_, desc.fileKey)).inverse();
    // Per unit of *scaled* density: density() already applies density_scale.
    sigmaA_ = desc.sigmaA;
    sigmaS_ = desc.sigmaS;

    // Smallest world-space voxel edge and the voxel volume.
    voxelSize_ = kInfinity;
    for (int c = 0; c < 3; ++c) {
        const Vec3 col(indexToWorld_.m[0][c], indexToWorld_.m[1][c], indexToWorld_.m[2][c]);
        voxelSize_ = std::min(voxelSize_, col.length());
    }
    voxelVolume_ = std::abs(indexToWorld_.determinant());

    // World bounds: the active index box, grown by one voxel for the trilinear footprint.
    const openvdb::CoordBBox ib = density_->evalActiveVoxelBoundingBox();
    if (!ib.empty()) bounds_ = worldBoxOfIndexBox(indexToWorld_, ib, 1.0);
    if (mask_) {  // a density mask can glow where there is no density
        const openvdb::CoordBBox mb = mask_->evalActiveVoxelBoundingBox();
        if (!mb.empty()) bounds_.extend(worldBoxOfIndexBox(maskWorldToIndex_.inverse(), mb, 1.0));
    }

    // Dense copies for the lookups of grids small enough (dense_copy.h): at most 1/16 of the
    // memory limit for all of them together.
    const uint64_t limit = memoryLimitBytes();
    uint64_t budget = limit == UINT64_MAX ? DenseCopy::kMaxBytes : limit / 16;
    for (auto [grid, copy] : {std::pair{&density_, &denseDensity_}, std::pair{&emission_, &denseEmission_},
                              std::pair{&mask_, &denseMask_}}) {
        if (!*grid) continue;
        *copy = DenseCopy::build(**grid, budget);
        if (*copy) budget -= (*copy)->bytes();
    }
}

uint64_t GridMedium::denseCopyBytes() const {
    uint64_t n = 0;
    for (const auto *c : {&denseDensity_, &denseEmission_, &denseMask_})
        if (*c) n += (*c)->bytes();
    return n;
}

Box3 GridMedium::worldBoxOfIndexBox(const Affine &indexToWorld, const openvdb::CoordBBox &b,
                                    double grow) {
    Box3 w;
    const Vec3 lo(b.min().x() - grow, b.min().y() - grow, b.min().z() - grow);
    const Vec3 hi(b.max().x() + grow, b.max().y() + grow, b.max().z() + grow);
    for (int i = 0; i < 8; ++i)
        w.extend(indexToWorld.apply(Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                                          i & 4 ? hi.z() : lo.z())));
    return w;
}


GridMedium::Accessor GridMedium::accessor() const {
    Accessor a{density_->getConstAccessor(), std::nullopt, std::nullopt};
    if (emission_) a.emission.emplace(emission_->getConstAccessor());
    if (mask_) a.mask.emplace(mask_->getConstAccessor());
    return a;
}

double GridMedium::density(const Vec3 &pWorld, Accessor &acc) const {
    const Vec3 idx = worldToIndex_.apply(pWorld);
    double v;
    if (!denseDensity_ || !denseDensity_->sample(idx, v)) v = sampleTree(acc.density, idx);
    return v * densityScale_;
}

double GridMedium::minDensityIn(const Box3 &world, Accessor &acc, long maxVoxels) const {
    if (world.empty()) return 0.0;
    Vec3 lo(kInfinity, kInfinity, kInfinity), hi(-kInfinity, -kInfinity, -kInfinity);
    for (int i = 0; i < 8; ++i) {
        const Vec3 c = worldToIndex_.apply(Vec3(i & 1 ? world.hi.x() : world.lo.x(),
                                                i & 2 ? world.hi.y() : world.lo.y(),
                                                i & 4 ? world.hi.z() : world.lo.z()));
        for (int a = 0; a < 3; ++a) { lo[a] = std::min(lo[a], c[a]); hi[a] = std::max(hi[a], c[a]); }
    }
    // A trilinear lookup at index position q reads voxels floor(q) .. floor(q) + 1.
    int64_t a[3], b[3];
    long count = 1;
    for (int k = 0; k < 3; ++k) {
        if (!(std::abs(lo[k]) < 1e9 && std::abs(hi[k]) < 1e9)) return 0.0;
        a[k] = int64_t(std::floor(lo[k]));
        b[k] = int64_t(std::floor(hi[k])) + 1;
        count *= long(b[k] - a[k] + 1);
        if (count > maxVoxels) return 0.0;
    }
    float m = std::numeric_limits<float>::max();
    if (denseDensity_ && denseDensity_->minPositive(a, b, m)) return double(m) * densityScale_;
    for (int64_t z = a[2]; z <= b[2]; ++z)
        for (int64_t y = a[1]; y <= b[1]; ++y)
            for (int64_t x = a[0]; x <= b[0]; ++x) {
                const openvdb::Coord ijk{int(x), int(y), int(z)};
                const float v = acc.density.getValue(ijk);
                if (!(v > 0.0f)) return 0.0;
                m = std::min(m, v);
            }
    return double(m) * densityScale_;
}

RGB GridMedium::emittedRadiance(const Vec3 &pWorld, Accessor &acc) const {
    if (!emission_) return RGB(0.0);
    const Vec3 idx = emissionWorldToIndex_.apply(pWorld);
    Stencil s;
    if (!denseEmission_ || !denseEmission_->stencil(idx, s)) treeStencil(*acc.emission, idx, s);
    if (emissionDesc_.mode == EmissionDesc::Mode::Color) {
        const double v = s.value();
        return v > 0 ? emissionDesc_.color * (emissionDesc_.scale * v) : RGB(0.0);
    }
    // Blackbody: the temperature is interpolated over the stencil's voxels that hold one (value
    // > 0; the others, the background above all, emit nothing), and their share of the
    // interpolation weight scales the radiance. Interpolating across a voxel without one, as if
    // it were 0 K, would pass through every cooler colour, each at full luminance in the
    // normalised mode, and tint the faces of any hot region (a uniform 3000 K box read 0.007 off
    // the Planckian locus through its faces); this keeps a region's colour to its edge and fades
    // it to 0 over the last voxel. Where all eight hold a temperature it is plain trilinear
    // interpolation, the cutoff's isotherm included.
    const BlackbodyTable &table = blackbody_ ? *blackbody_ : blackbody();
    const double offset = emissionDesc_.temperatureOffset, perUnit = emissionDesc_.temperatureScale;
    if (s.uniform) {
        const double v = s.c[0][0][0];
        return v > 0 ? table(offset + perUnit * v) * emissionDesc_.scale : RGB(0.0);
    }
    float held[2][2][2], value[2][2][2];
    bool all = true, any = false;
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y)
            for (int z = 0; z < 2; ++z) {
                const float v = s.c[x][y][z];
                const bool h = v > 0;
                held[x][y][z] = h ? 1.0f : 0.0f;
                value[x][y][z] = h ? v : 0.0f;
                all &= h;
                any |= h;
            }
    if (!any) return RGB(0.0);
    if (all) return table(offset + perUnit * s.value()) * emissionDesc_.scale;
    const double weight = trilinear(held, s.u, s.v, s.w);
    if (!(weight > 0)) return RGB(0.0);
    const double v = trilinear(value, s.u, s.v, s.w) / weight;
    return table(offset + perUnit * v) * (weight * emissionDesc_.scale);
}

RGB GridMedium::emissionSource(const Vec3 &pWorld, double density, Accessor &acc) const {
    if (!emission_) return RGB(0.0);
    double d = density;
    if (mask_) {
        const Vec3 idx = maskWorldToIndex_.apply(pWorld);
        double mv;
        if (!denseMask_ || !denseMask_->sample(idx, mv)) mv = sampleTree(*acc.mask, idx);
        d = mv * densityScale_;
    }
    if (!(d > 0)) return RGB(0.0);
    return sigmaA_ * d * emittedRadiance(pWorld, acc);
}

namespace {
/// f(index box, max value) for every leaf (max over all its values) and active tile.
void forEachBlock(const openvdb::FloatGrid &grid,
                  const std::function<void(const openvdb::CoordBBox &, float)> &f) {
    // Leaves as 2×2×2 blocks of 4³ voxels, each with the maximum of its own voxels (a leaf's
    // maximum over all 8³ is a loose bound where the density is steep; measured: dense smoke's
    // shadow rays made ~13.5 tentative collisions each with whole-leaf maxima). Callers grow each
    // block by a voxel, which covers every trilinear stencil that reads one of its voxels.
    using Leaf = openvdb::FloatTree::LeafNodeType;
    constexpr int kHalf = int(Leaf::DIM) / 2;
    const auto &tree = grid.tree();
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        const float *v = leaf->buffer().data();
        float mx[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        for (openvdb::Index n = 0; n < Leaf::SIZE; ++n) {
            const openvdb::Coord c = Leaf::offsetToLocalCoord(n);
            float &m = mx[(c.x() / kHalf) << 2 | (c.y() / kHalf) << 1 | (c.z() / kHalf)];
            m = std::max(m, v[n]);
        }
        const openvdb::Coord o = leaf->origin();
        for (int b = 0; b < 8; ++b) {
            if (!(mx[b] > 0.0f)) continue;
            const openvdb::Coord lo(o.x() + (b >> 2 & 1) * kHalf, o.y() + (b >> 1 & 1) * kHalf,
                                    o.z() + (b & 1) * kHalf);
            f(openvdb::CoordBBox(lo, lo + openvdb::Coord(kHalf - 1)), mx[b]);
        }
    }
    for (auto it = tree.cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue()) continue;  // voxels were covered leaf by leaf
        if (*it > 0.0f) f(it.getBoundingBox(), *it);
    }
}
}  // namespace

void GridMedium::forEachDensityBlock(const std::function<void(const Box3 &, double)> &f) const {
    forEachBlock(*density_, [&](const openvdb::CoordBBox &b, float mx) {
        f(worldBoxOfIndexBox(indexToWorld_, b, 1.0), double(mx) * densityScale_);
    });
}

void GridMedium::forEachMaskBlock(const std::function<void(const Box3 &)> &f) const {
    if (!mask_) return;
    const Affine maskToWorld = maskWorldToIndex_.inverse();
    forEachBlock(*mask_, [&](const openvdb::CoordBBox &b, float) {
        f(worldBoxOfIndexBox(maskToWorld, b, 1.0));
    });
}

void GridMedium::forEachEmissionVoxel(const std::function<void(const Vec3 &, double, int)> &f) const {
    if (!emission_) return;
    const Affine &emissionToWorld = emissionIndexToWorld_;
    const double voxelVolume = std::abs(emissionToWorld.determinant());
    constexpr int kBlock = int(openvdb::FloatTree::LeafNodeType::DIM);
    const auto at = [&](const openvdb::Coord &c) { return emissionToWorld.apply(Vec3(c.x(), c.y(), c.z())); };
    openvdb::MaskTree emitting;  // the cells reported, dilated below to their rim
    for (auto it = emission_->tree().cbeginValueOn(); it; ++it) {
        if (!(*it > 0.0f)) continue;
        if (it.isVoxelValue()) {
            f(at(it.getCoord()), voxelVolume, 1);
            emitting.setValueOn(it.getCoord());
        } else {  // active tile: its 8³ blocks (tiles are whole multiples of a leaf)
            const openvdb::CoordBBox b = it.getBoundingBox();
            for (int z = b.min().z(); z <= b.max().z(); z += kBlock)
                for (int y = b.min().y(); y <= b.max().y(); y += kBlock)
                    for (int x = b.min().x(); x <= b.max().x(); x += kBlock) {
                        const double h = 0.5 * (kBlock - 1);
                        f(emissionToWorld.apply(Vec3(x + h, y + h, z + h)),
                          voxelVolume * kBlock * kBlock * kBlock, kBlock);
                    }
        }
    }
    // The rim: a voxel next to an emitting one (faces, edges and corners) emits inside its cell
    // although its own value is 0, because lookups interpolate trilinearly between voxel
    // centres. It is reported too (size 1), once. Around emitting voxels only, not tiles: a
    // tile's rim is a surface of voxels that grows with the tile (a crafted file's huge tile
    // would take minutes), and caches keep their tiles inside, next to emitting voxels.
    openvdb::tools::dilateActiveValues(emitting, 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    const auto acc = emission_->getConstAccessor();
    for (auto it = emitting.cbeginValueOn(); it; ++it) {
        if (!it.isVoxelValue() || acc.getValue(it.getCoord()) > 0.0f) continue;
        f(at(it.getCoord()), voxelVolume, 1);
    }
}

}  // namespace vdbp
