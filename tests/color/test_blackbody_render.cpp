// Blackbody colour through the product's whole path: `vdb_photon render` with the bundled OCIO
// config, the EXR read back and taken to CIE XYZ by the matrix of its own `chromaticities`
// attribute (the standard RGB→XYZ construction from primaries and white, written out here), then
// compared with colour-science's Planckian locus (tests/color/planckian_locus_table.h).
//
// The scene: a slab of uniform density, purely absorbing (σ_s 0), no lights, whose temperature
// grid holds one temperature per block of 8 voxels along x (1000 K … 12000 K every 500 K, and
// 6504 K). A distant narrow camera looks through the slab along z, 8 voxels deep; the middle
// pixels of each block see one temperature inside the slab, so their colour is the emitted one.
// Fails with the temperature interpolated across the background as if it were 0 K (0.008 off at
// 2000 K through the slab's faces) or with the config's D65-adapted XYZ matrix in ACEScg (0.009
// off everywhere).
#include "color/planckian_locus_table.h"
#include "support/run_binary.h"

#include <ImfChromaticities.h>
#include <ImfInputFile.h>
#include <ImfStandardAttributes.h>
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>

#include <fstream>

using namespace vdbp;
using namespace vdbp::test;
using vdbp_test::kPlanckianLocus;

namespace {

constexpr int kBlock = 8;                     // voxels per temperature along x
constexpr int kPixelsPerBlock = 4;            // 2 voxels a pixel
constexpr int kBlocks = int(std::size(kPlanckianLocus));
constexpr int kDepth = 8, kHeight = 8;        // voxels along z and y
constexpr double kVoxel = 1.0 / 64.0;

/// density: 1 over the slab; temperature: the block's kelvin over the same voxels and @p pad more
/// all round. Without a pad the temperature falls to the background (0) across the density's
/// trilinear fringe, as a cache's does at its edges; with one the fringe sees the inside's.
void writeSlab(const std::string &path, int pad) {
    openvdb::initialize();
    auto density = openvdb::FloatGrid::create(0.0f), temperature = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    temperature->setName("temperature");
    const auto xform = openvdb::math::Transform::createLinearTransform(kVoxel);
    density->setTransform(xform);
    temperature->setTransform(xform->copy());
    density->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto d = density->getAccessor();
    auto t = temperature->getAccessor();
    for (int i = -pad; i < kBlocks * kBlock + pad; ++i)
        for (int j = -pad; j < kHeight + pad; ++j)
            for (int k = -pad; k < kDepth + pad; ++k) {
                const int block = std::clamp(i / kBlock - (i < 0), 0, kBlocks - 1);
                t.setValue(openvdb::Coord(i, j, k), float(kPlanckianLocus[block].kelvin));
                const bool inside = i >= 0 && i < kBlocks * kBlock && j >= 0 && j < kHeight &&
                                    k >= 0 && k < kDepth;
                if (inside) d.setValue(openvdb::Coord(i, j, k), 1.0f);
            }
    openvdb::io::File(path).write({density, temperature});
}

std::string sceneJson(const std::string &vdb, const std::string &space) {
    // Voxel centres run from 0 to (n-1)·voxel; the slab's middle in x and y:
    const double cx = (kBlocks * kBlock - 1) * kVoxel / 2, cy = (kHeight - 1) * kVoxel / 2;
    // `fov` is vertical: the image is 4 pixels high, i.e. 8 voxels.
    const double halfHeight = 4 * (kBlock / kPixelsPerBlock) * kVoxel / 2, distance = 50.0;
    const double fov = 2.0 * std::atan(halfHeight / distance) * 180.0 / 3.14159265358979323846;
    std::ostringstream s;
    s.precision(17);
    s << R"({"camera": {"position": [)" << cx << ", " << cy << ", " << distance << R"(], "look_at": [)" << cx
      << ", " << cy << R"(, 0], "fov": )" << fov << R"(, "resolution": [)" << kBlocks * kPixelsPerBlock
      << R"(, 4]},
  "volumes": [{"file": ")" << vdb << R"(", "sigma_a": 8, "sigma_s": 0,
               "emission": {"grid": "temperature", "mode": "blackbody", "intensity": "normalized",
                            "temperature_scale": 1, "cutoff": 500}}],
  "lights": [],
  "color": {"rendering_space": ")" << space << R"("},
  "render": {"integrator": "path", "spp": 4, "seed": 1}
})";
    return s.str();
}

/// The RGB→XYZ matrix of primaries and white (SMPTE RP 177): columns are the primaries' XYZ
/// scaled so that RGB (1, 1, 1) maps to the white with Y = 1.
std::array<std::array<double, 3>, 3> rgbToXyz(const Imf::Chromaticities &c) {
    using V3 = std::array<double, 3>;
    auto xyz = [](const Imath::V2f &p) { return V3{p.x / p.y, 1.0, (1.0 - p.x - p.y) / p.y}; };
    const auto r = xyz(c.red), g = xyz(c.green), b = xyz(c.blue), w = xyz(c.white);
    // Solve [r g b] · s = w by Cramer's rule.
    auto det = [](const V3 &a, const V3 &b2, const V3 &c2) {
        return a[0] * (b2[1] * c2[2] - b2[2] * c2[1]) - b2[0] * (a[1] * c2[2] - a[2] * c2[1]) +
               c2[0] * (a[1] * b2[2] - a[2] * b2[1]);
    };
    const double d = det(r, g, b);
    const double sr = det(w, g, b) / d, sg = det(r, w, b) / d, sb = det(r, g, w) / d;
    std::array<std::array<double, 3>, 3> m{};
    for (int i = 0; i < 3; ++i) m[i] = {r[i] * sr, g[i] * sg, b[i] * sb};
    return m;
}

struct Measured {
    double kelvin, x, y;
};

/// Renders the slab in @p space and returns the xy of each block's middle pixels.
std::vector<Measured> renderLocus(const std::string &space, int pad, std::string *chromaticitiesText) {
    TempDir dir;
    const std::string vdb = dir.file("slab.vdb"), scene = dir.file("scene.json"), out = dir.file("out.exr");
    writeSlab(vdb, pad);
    std::ofstream(scene) << sceneJson(vdb, space);
    const RunResult r = runBinary(dir, "render " + q(scene) + " -o " + q(out));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    if (r.exitCode != 0) return {};

    Imf::InputFile in(out.c_str());
    EXPECT_TRUE(Imf::hasChromaticities(in.header())) << "no chromaticities in " << out;
    const Imf::Chromaticities c = Imf::chromaticities(in.header());
    std::ostringstream text;
    text << "primaries r(" << c.red << ") g(" << c.green << ") b(" << c.blue << ") white(" << c.white << ")";
    *chromaticitiesText = text.str();
    const auto m = rgbToXyz(c);

    const ExrContents exr = readExr(out);
    const int w = exr.width();
    std::vector<Measured> result;
    for (int b = 0; b < kBlocks; ++b) {
        double rgb[3] = {0, 0, 0};
        for (int y = 1; y <= 2; ++y)
            for (int x = b * kPixelsPerBlock + 1; x <= b * kPixelsPerBlock + 2; ++x)
                for (int ch = 0; ch < 3; ++ch)
                    rgb[ch] += exr.channels.at(std::string(1, "RGB"[ch]))[size_t(y) * w + x];
        double xyz[3];
        for (int i = 0; i < 3; ++i) xyz[i] = m[i][0] * rgb[0] + m[i][1] * rgb[1] + m[i][2] * rgb[2];
        const double s = xyz[0] + xyz[1] + xyz[2];
        result.push_back({kPlanckianLocus[b].kelvin, xyz[0] / s, xyz[1] / s});
    }
    return result;
}

void expectOnTheLocus(const std::string &space, double fromKelvin, int pad) {
    std::string prim;
    const std::vector<Measured> got = renderLocus(space, pad, &prim);
    ASSERT_EQ(got.size(), size_t(kBlocks));
    double worst = 0;
    for (int b = 0; b < kBlocks; ++b) {
        const auto &p = kPlanckianLocus[b];
        if (p.kelvin < fromKelvin) continue;
        const double d = std::max(std::abs(got[b].x - p.x), std::abs(got[b].y - p.y));
        worst = std::max(worst, d);
        EXPECT_LT(d, 0.002) << space << " (temperature pad " << pad << ") at " << p.kelvin
                            << " K: rendered xy (" << got[b].x << ", " << got[b].y
                            << "), the locus (" << p.x << ", " << p.y << "); " << prim;
    }
    ::testing::Test::RecordProperty("worst_xy_" + space + "_pad" + std::to_string(pad),
                                    std::to_string(worst));
}

}  // namespace

// Rec.709 holds the locus from ~1900 K up (below, blue is negative and clipped). Both with the
// temperature ending where the density does (the slab's faces) and reaching past it.
TEST(BlackbodyRender, LinRec709FollowsThePlanckianLocus) {
    for (int pad : {0, 2}) expectOnTheLocus("lin_rec709", 2000.0, pad);
}

// ACEScg holds the whole locus from 1000 K; its EXR states the ACES white, not D65.
TEST(BlackbodyRender, AcescgFollowsThePlanckianLocus) {
    for (int pad : {0, 2}) expectOnTheLocus("ACEScg", 1000.0, pad);
}
