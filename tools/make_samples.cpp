// vdb_photon_make_samples — writes the procedural sample volumes shipped in vdb_samples/.
//
// Usage: vdb_photon_make_samples OUTDIR
//
// | file          | grids                                   | extent (world)            | voxel  |
// |---------------|-----------------------------------------|---------------------------|--------|
// | cloud.vdb     | density (fog, 0..1)                     | about [-1,1]^3, centred   | 2/96   |
// | fireball.vdb  | density (smoke, 0..1)                   | about [-0.85,0.85] x      | 0.025  |
// |               | temperature (0..1.5, unitless: the      |   [-0.95,1.3] x           |        |
// |               |   scene maps T = 1600 K x temperature)  |                           |        |
// |               | flame (0..1, hot core)                  |   [-0.85,0.85]            |        |
// |               | velocity (vec3s, world units/s, half)   |                           | 0.05   |
// | slab.vdb      | density (smoke slab, 0.35..1)           | [-1,1] x [-0.6,0.1] x     | 0.025  |
// |               |                                         |   [-1,1]                  |        |
// | haze.vdb      | density (haze, 0.6..1)                  | [-1.5,1.5] x [0,2] x      | 0.05   |
// |               |                                         |   [-1.5,1.5]              |        |
//
// Everything is a pure function of position through our own hashed gradient noise (fixed seeds,
// no std::random_device), so the files are identical on every run and machine (up to the UUID
// OpenVDB stamps into each file header). Values below 1e-3 are left inactive; constant interiors
// are pruned to tiles; Blosc compression with active-mask compression.
#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/Prune.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace {

using openvdb::Coord;
using openvdb::Vec3d;

// ---------------------------------------------------------------------------------------------
// Deterministic noise
// ---------------------------------------------------------------------------------------------

uint64_t mix64(uint64_t x) {
    x ^= x >> 30; x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27; x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

/// Hash of a lattice point and a seed.
uint64_t hash3(int64_t x, int64_t y, int64_t z, uint64_t seed) {
    return mix64(uint64_t(x) * 0x9e3779b97f4a7c15ULL ^ mix64(uint64_t(y) + 0x632be59bd9b4e019ULL) ^
                 mix64(uint64_t(z) * 0xd6e8feb86659fd93ULL + seed));
}

double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

/// Gradient dotted with the offset: one of the 12 cube-edge directions (Perlin 2002).
double gradDot(uint64_t h, double x, double y, double z) {
    switch (h % 12) {
        case 0: return x + y;  case 1: return -x + y;  case 2: return x - y;  case 3: return -x - y;
        case 4: return x + z;  case 5: return -x + z;  case 6: return x - z;  case 7: return -x - z;
        case 8: return y + z;  case 9: return -y + z; case 10: return y - z; default: return -y - z;
    }
}

/// Gradient noise in about [-1, 1], zero on lattice points.
double noise(const Vec3d &p, uint64_t seed) {
    const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
    const int64_t ix = int64_t(fx), iy = int64_t(fy), iz = int64_t(fz);
    const double x = p.x() - fx, y = p.y() - fy, z = p.z() - fz;
    const double u = fade(x), v = fade(y), w = fade(z);
    auto corner = [&](int dx, int dy, int dz) {
        return gradDot(hash3(ix + dx, iy + dy, iz + dz, seed), x - dx, y - dy, z - dz);
    };
    auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    const double x00 = lerp(corner(0, 0, 0), corner(1, 0, 0), u);
    const double x10 = lerp(corner(0, 1, 0), corner(1, 1, 0), u);
    const double x01 = lerp(corner(0, 0, 1), corner(1, 0, 1), u);
    const double x11 = lerp(corner(0, 1, 1), corner(1, 1, 1), u);
    return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

/// Fractal sum; @p billow sums |noise| (cauliflower lumps) instead of signed noise.
double fbm(const Vec3d &p, uint64_t seed, int octaves, bool billow) {
    double sum = 0, amp = 0.5, freq = 1, norm = 0;
    for (int o = 0; o < octaves; ++o) {
        const double n = noise(p * freq, seed + uint64_t(o) * 7919);
        sum += amp * (billow ? std::fabs(n) : n);
        norm += amp;
        amp *= 0.5;
        freq *= 2.03;  // not exactly 2, so octaves do not line up on lattice points
    }
    return sum / norm;
}

double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

/// Polynomial smooth minimum (blends two distances over width k).
double smin(double a, double b, double k) {
    const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
    return b + (a - b) * h - k * h * (1.0 - h);
}

// ---------------------------------------------------------------------------------------------
// Grid building
// ---------------------------------------------------------------------------------------------

/// Samples @p field at every voxel centre of @p box (in parallel) and stores the values of at
/// least @p threshold as active voxels of a new grid with voxel size @p voxel.
openvdb::FloatGrid::Ptr sampleGrid(const std::string &name, double voxel,
                                   const openvdb::CoordBBox &box,
                                   const std::function<float(const Vec3d &)> &field,
                                   float threshold = 1e-3f) {
    const openvdb::Coord dim = box.dim();
    const size_t n = size_t(dim.x()) * dim.y() * dim.z();
    std::vector<float> values(n);
    tbb::parallel_for(0, dim.z(), [&](int k) {
        for (int j = 0; j < dim.y(); ++j)
            for (int i = 0; i < dim.x(); ++i) {
                const Coord c = box.min() + Coord(i, j, k);
                values[(size_t(k) * dim.y() + j) * dim.x() + i] = field(c.asVec3d() * voxel);
            }
    });

    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName(name);
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    auto acc = grid->getAccessor();
    for (int k = 0; k < dim.z(); ++k)
        for (int j = 0; j < dim.y(); ++j)
            for (int i = 0; i < dim.x(); ++i) {
                const float v = values[(size_t(k) * dim.y() + j) * dim.x() + i];
                if (v >= threshold) acc.setValue(box.min() + Coord(i, j, k), v);
            }
    openvdb::tools::prune(grid->tree(), 1e-4f);  // constant interiors become tiles
    return grid;
}

/// Box of voxel indices covering [lo, hi] in world space.
openvdb::CoordBBox indexBox(const Vec3d &lo, const Vec3d &hi, double voxel) {
    return openvdb::CoordBBox(Coord::floor(lo / voxel), Coord::ceil(hi / voxel));
}

// ---------------------------------------------------------------------------------------------
// The cloud: a union of spheres with a flat base and billowy fractal displacement
// ---------------------------------------------------------------------------------------------

float cloudDensity(const Vec3d &world) {
    const Vec3d p = world / 1.08;  // the shape below spans ~1.85 units; scale it to ~2
    struct Sphere { Vec3d c; double r; };
    static const Sphere spheres[] = {
        {{0.00, -0.05, 0.00}, 0.52}, {{-0.45, -0.15, 0.08}, 0.38}, {{0.45, -0.12, -0.05}, 0.40},
        {{0.12, 0.28, 0.05}, 0.36},  {{-0.22, 0.18, -0.12}, 0.32}, {{0.22, -0.18, 0.30}, 0.28},
        {{-0.10, -0.20, -0.32}, 0.30},
    };
    double d = 1e9;
    for (const Sphere &s : spheres) d = smin(d, (p - s.c).length() - s.r, 0.12);

    // A flattish base, as condensation starts at one height.
    const double base = -0.40;
    d = std::max(d, base - p.y());

    // Cauliflower lumps, weaker towards the base; a little signed noise for the wisps.
    const double up = smoothstep(base, base + 0.35, p.y());
    d -= (0.06 + 0.16 * up) * fbm(p * 2.6 + Vec3d(11.3, 5.7, -3.1), 101, 5, true);
    d += 0.05 * fbm(p * 7.0 + Vec3d(-2.9, 8.1, 4.4), 202, 3, false);

    return float(smoothstep(0.0, 0.10, -d));
}

// ---------------------------------------------------------------------------------------------
// The slab (volume caustics) and the haze (god rays): boxes of gently varying density
// ---------------------------------------------------------------------------------------------

/// 1 inside the box [lo, hi] shrunk by `edge`, falling smoothly to 0 at its faces.
double boxMask(const Vec3d &p, const Vec3d &lo, const Vec3d &hi, double edge) {
    double m = 1.0;
    for (int a = 0; a < 3; ++a)
        m *= smoothstep(lo[a], lo[a] + edge, p[a]) * smoothstep(hi[a], hi[a] - edge, p[a]);
    return m;
}

float slabDensity(const Vec3d &p) {
    const double m = boxMask(p, Vec3d(-1.0, -0.6, -1.0), Vec3d(1.0, 0.1, 1.0), 0.05);
    return float(m * (0.675 + 0.325 * fbm(p * 3.0 + Vec3d(1.7, -4.2, 2.3), 606, 4, false)));
}

float hazeDensity(const Vec3d &p) {
    const double m = boxMask(p, Vec3d(-1.5, 0.0, -1.5), Vec3d(1.5, 2.0, 1.5), 0.1);
    return float(m * (0.8 + 0.2 * fbm(p * 1.5 + Vec3d(-3.3, 0.9, 5.1), 707, 3, false)));
}

// ---------------------------------------------------------------------------------------------
// The fireball: a hot core, a turbulent smoke ball stretched upwards, expanding gas
// ---------------------------------------------------------------------------------------------

const Vec3d kFireCentre(0.0, -0.15, 0.0);

/// Distance from the centre, stretched upwards so hot gas rises into a plume.
double plumeRadius(const Vec3d &p, double stretch) {
    Vec3d q = p - kFireCentre;
    if (q.y() > 0) q.y() /= stretch;
    return q.length();
}

float fireFlame(const Vec3d &p) {
    const double r = plumeRadius(p, 1.3) + 0.14 * fbm(p * 3.5, 303, 4, false);
    const double detail = 0.75 + 0.25 * fbm(p * 9.0, 404, 3, true);
    return float(std::clamp(smoothstep(0.40, 0.08, r) * detail / 0.88, 0.0, 1.0));
}

float fireTemperature(const Vec3d &p) {
    const double r = plumeRadius(p, 1.5) + 0.16 * fbm(p * 3.0, 505, 4, false);
    return float(1.5 * smoothstep(0.62, 0.06, r));
}

float fireSmoke(const Vec3d &p) {
    const double r =
        plumeRadius(p, 1.7) + 0.20 * fbm(p * 2.8 + Vec3d(3.3, 1.1, 7.7), 606, 5, false);
    const double ball = smoothstep(0.80, 0.58, r);
    const double detail = 0.45 + 0.55 * fbm(p * 6.0, 707, 4, true) / 0.6;
    const double burnt = 1.0 - 0.5 * fireFlame(p);  // the flame consumes some soot
    return float(std::clamp(ball * detail * burnt, 0.0, 1.0));
}

/// Radial expansion from the hot core plus buoyant rise, where there is gas.
openvdb::Vec3SGrid::Ptr fireVelocity(double voxel, const openvdb::CoordBBox &box) {
    auto grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    grid->setName("velocity");
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    grid->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    grid->setSaveFloatAsHalf(true);
    auto acc = grid->getAccessor();
    for (auto it = box.begin(); it; ++it) {
        const Vec3d p = (*it).asVec3d() * voxel;
        const double smoke = fireSmoke(p), temp = fireTemperature(p);
        if (smoke < 1e-3 && temp < 1e-3) continue;
        Vec3d q = p - kFireCentre;
        const double len = std::max(q.length(), 1e-6);
        const Vec3d v = q / len * (0.8 * temp / 1.5) + Vec3d(0.0, 0.6 * temp + 0.2 * smoke, 0.0);
        acc.setValue(*it, openvdb::Vec3s(float(v.x()), float(v.y()), float(v.z())));
    }
    return grid;
}

// ---------------------------------------------------------------------------------------------
// Output
// ---------------------------------------------------------------------------------------------

/// ∫ density dl along the axis @p axis through the grid's box centre (world units).
double densityIntegral(const openvdb::FloatGrid &grid, int axis) {
    const openvdb::CoordBBox b = grid.evalActiveVoxelBoundingBox();
    Coord c = Coord::round(b.getCenter());
    double sum = 0;
    auto acc = grid.getConstAccessor();
    for (int i = b.min()[axis]; i <= b.max()[axis]; ++i) {
        c[axis] = i;
        sum += acc.getValue(c);
    }
    return sum * grid.voxelSize()[axis];
}

void report(const openvdb::GridBase &base) {
    std::printf("  %-12s %-6s active %9llu", base.getName().c_str(), base.valueType().c_str(),
                (unsigned long long)base.activeVoxelCount());
    if (const auto *g = dynamic_cast<const openvdb::FloatGrid *>(&base)) {
        float lo = 1e30f, hi = -1e30f;
        for (auto it = g->cbeginValueOn(); it; ++it) {
            lo = std::min(lo, *it);
            hi = std::max(hi, *it);
        }
        std::printf("  range %.4g..%.4g  int(rho dl) through centre x %.3f y %.3f z %.3f", lo, hi,
                    densityIntegral(*g, 0), densityIntegral(*g, 1), densityIntegral(*g, 2));
    } else if (const auto *v = dynamic_cast<const openvdb::Vec3SGrid *>(&base)) {
        double hi = 0;
        for (auto it = v->cbeginValueOn(); it; ++it) hi = std::max(hi, double(it->length()));
        std::printf("  |v| max %.4g", hi);
    }
    const openvdb::CoordBBox b = base.evalActiveVoxelBoundingBox();
    std::printf("  bbox [%d,%d,%d]..[%d,%d,%d]\n", b.min().x(), b.min().y(), b.min().z(),
                b.max().x(), b.max().y(), b.max().z());
}

void writeFile(const std::string &path, const openvdb::GridPtrVec &grids) {
    openvdb::io::File file(path);
    file.setCompression(openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("vdb_photon_make_samples"));
    file.write(grids, meta);
    file.close();
    std::printf("%s\n", path.c_str());
    for (const auto &g : grids) report(*g);
}

}  // namespace

int main(int argc, char **argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s OUTDIR\n", argv[0]);
        return 2;
    }
    const std::string outDir = argv[1];
    try {
        openvdb::initialize();
        std::filesystem::create_directories(outDir);

        // cloud.vdb: ~96 voxels across a 2-unit extent.
        const double cloudVoxel = 2.0 / 96.0;
        auto cloud = sampleGrid("density", cloudVoxel,
                                indexBox(Vec3d(-1.1), Vec3d(1.1), cloudVoxel), cloudDensity);
        writeFile(outDir + "/cloud.vdb", {cloud});

        // fireball.vdb: scalar grids at 0.025, velocity at half resolution.
        const double fireVoxel = 0.025;
        const Vec3d lo(-0.95, -0.95, -0.95), hi(0.95, 1.45, 0.95);
        const auto fireBox = indexBox(lo, hi, fireVoxel);
        auto smoke = sampleGrid("density", fireVoxel, fireBox, fireSmoke);
        auto temperature = sampleGrid("temperature", fireVoxel, fireBox, fireTemperature);
        temperature->insertMeta("units", openvdb::StringMetadata("unitless; T = 1600 K x value"));
        auto flame = sampleGrid("flame", fireVoxel, fireBox, fireFlame);
        auto velocity = fireVelocity(2 * fireVoxel, indexBox(lo, hi, 2 * fireVoxel));
        writeFile(outDir + "/fireball.vdb", {smoke, temperature, flame, velocity});

        // slab.vdb and haze.vdb: the surface samples' media (glass caustics, god rays).
        const double slabVoxel = 0.025;
        writeFile(outDir + "/slab.vdb",
                  {sampleGrid("density", slabVoxel,
                              indexBox(Vec3d(-1.05, -0.65, -1.05), Vec3d(1.05, 0.15, 1.05), slabVoxel),
                              slabDensity)});
        const double hazeVoxel = 0.05;
        writeFile(outDir + "/haze.vdb",
                  {sampleGrid("density", hazeVoxel,
                              indexBox(Vec3d(-1.55, -0.05, -1.55), Vec3d(1.55, 2.05, 1.55), hazeVoxel),
                              hazeDensity)});
    } catch (const std::exception &e) {
        std::fprintf(stderr, "vdb_photon_make_samples: %s\n", e.what());
        return 1;
    }
    return 0;
}
