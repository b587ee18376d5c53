#include "support/test_scenes.h"

#include "integrators/renderer.h"
#include "io/vdb_reader.h"
#include "photons/photon_tracer.h"

#include <openvdb/io/File.h>
#include <tbb/parallel_for.h>

#include <stdexcept>
#include <unistd.h>

namespace fs = std::filesystem;

namespace vdbp::test {

// ---------------------------------------------------------------------------------------------
// Temporary files
// ---------------------------------------------------------------------------------------------

TempDir::TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "vdbp_test_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed for " + tmpl);
    path_ = tmpl;
}

TempDir::~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
}

std::string TempDir::file(const std::string &name) const { return (path_ / name).string(); }

// ---------------------------------------------------------------------------------------------
// Grids
// ---------------------------------------------------------------------------------------------

namespace {

openvdb::FloatGrid::Ptr emptyCube(const std::string &name, int n, double voxel, const Vec3 &center) {
    initializeOpenVdb();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName(name);
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto xf = openvdb::math::Transform::createLinearTransform(voxel);
    xf->postTranslate(center - Vec3(0.5 * (n - 1) * voxel));
    grid->setTransform(xf);
    return grid;
}

}  // namespace

openvdb::FloatGrid::Ptr makeCubeGrid(const std::string &name, int n, double voxel, float value,
                                     const Vec3 &center, int pad) {
    auto grid = emptyCube(name, n, voxel, center);
    const openvdb::CoordBBox box(openvdb::Coord(-pad), openvdb::Coord(n - 1 + pad));
    grid->tree().fill(box, value, /*active=*/true);
    return grid;
}

openvdb::FloatGrid::Ptr makeBoxGrid(const std::string &name, const openvdb::Coord &dims,
                                    const Vec3 &voxel, float value, const Vec3 &center) {
    auto grid = emptyCube(name, 1, 1.0, Vec3(0, 0, 0));
    auto xf = openvdb::math::Transform::createLinearTransform();
    xf->preScale(voxel);
    Vec3 offset;
    for (int a = 0; a < 3; ++a) offset[a] = center[a] - 0.5 * (dims[a] - 1) * voxel[a];
    xf->postTranslate(offset);
    grid->setTransform(xf);
    grid->tree().fill(openvdb::CoordBBox(openvdb::Coord(0), dims - openvdb::Coord(1)), value, true);
    return grid;
}

openvdb::FloatGrid::Ptr makeCubeGrid(const std::string &name, int n, double voxel,
                                     const VoxelFn &f, const Vec3 &center) {
    auto grid = emptyCube(name, n, voxel, center);
    auto acc = grid->getAccessor();
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const float v = f(i, j, k);
                if (v > 0.0f) acc.setValueOn(openvdb::Coord(i, j, k), v);
            }
    return grid;
}

openvdb::FloatGrid::Ptr makeBlobGrid(const std::string &name, int n, double voxel, double radius) {
    return makeCubeGrid(name, n, voxel, [=](int i, int j, int k) {
        const Vec3 p = cubeVoxelCenter(n, voxel, Vec3(0, 0, 0), i, j, k);
        return float(std::max(0.0, 1.0 - p.lengthSqr() / (radius * radius)));
    });
}

Vec3 cubeVoxelCenter(int n, double voxel, const Vec3 &center, int i, int j, int k) {
    return center + Vec3(i - 0.5 * (n - 1), j - 0.5 * (n - 1), k - 0.5 * (n - 1)) * voxel;
}

void writeVdb(const std::string &path, const openvdb::GridPtrVec &grids) {
    initializeOpenVdb();
    openvdb::io::File(path).write(grids);
}

// ---------------------------------------------------------------------------------------------
// Scene descriptions
// ---------------------------------------------------------------------------------------------

VolumeDesc volumeDesc(const std::string &file, const RGB &sigmaA, const RGB &sigmaS, double g,
                      const std::string &densityGrid) {
    VolumeDesc v;
    v.file = file;
    v.fileKey = file;
    v.densityGrid = densityGrid;
    v.sigmaA = sigmaA;
    v.sigmaS = sigmaS;
    v.phaseG = g;
    v.keyPath = "volumes[0]";
    return v;
}

void setColorEmission(VolumeDesc &v, const std::string &grid, const RGB &color, double scale) {
    v.emission.mode = EmissionDesc::Mode::Color;
    v.emission.grid = grid;
    v.emission.color = color;
    v.emission.scale = scale;
}

LightDesc environmentLight(const RGB &radiance, bool visible) {
    LightDesc l;
    l.type = LightDesc::Type::Environment;
    l.radiance = radiance;
    l.visible = visible;
    return l;
}

LightDesc directionalLight(const Vec3 &direction, const RGB &irradiance) {
    LightDesc l;
    l.type = LightDesc::Type::Directional;
    l.direction = direction.unit();
    l.irradiance = irradiance;
    return l;
}

LightDesc pointLight(const Vec3 &position, const RGB &intensity) {
    LightDesc l;
    l.type = LightDesc::Type::Point;
    l.position = position;
    l.intensity = intensity;
    return l;
}

LightDesc spotLight(const Vec3 &position, const Vec3 &direction, const RGB &intensity,
                    double coneDeg, double falloffDeg) {
    LightDesc l;
    l.type = LightDesc::Type::Spot;
    l.position = position;
    l.direction = direction.unit();
    l.intensity = intensity;
    l.coneAngleDeg = coneDeg;
    l.falloffAngleDeg = falloffDeg;
    return l;
}

LightDesc quadLight(const Vec3 &corner, const Vec3 &edgeU, const Vec3 &edgeV, const RGB &radiance,
                    bool visible) {
    LightDesc l;
    l.type = LightDesc::Type::Quad;
    l.corner = corner;
    l.edgeU = edgeU;
    l.edgeV = edgeV;
    l.radiance = radiance;
    l.visible = visible;
    return l;
}

CameraDesc camera(const Vec3 &position, const Vec3 &lookAt, double fovDeg, int width, int height,
                  const Vec3 &up) {
    CameraDesc c;
    c.position = position;
    c.lookAt = lookAt;
    c.up = up;
    c.fovDeg = fovDeg;
    c.width = width;
    c.height = height;
    return c;
}

Media makeMedia(const std::vector<std::pair<VolumeDesc, openvdb::FloatGrid::Ptr>> &volumes) {
    std::vector<std::unique_ptr<GridMedium>> media;
    for (const auto &[desc, grid] : volumes)
        media.push_back(std::make_unique<GridMedium>(desc, grid, nullptr));
    return Media(std::move(media));
}

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

TestRenderer::TestRenderer(const SceneDesc &desc) : job_(std::make_unique<RenderJob>(desc)) {
    // The steps `vdb_photon render` runs: pass 1 only for the photon integrator when something
    // scatters, then the index and the integrator.
    if (job_->runsPhotonPass()) {
        job_->tracePhotons();
        job_->indexPhotons();
    }
    job_->prepare();
}

TestRenderer::~TestRenderer() = default;

Image TestRenderer::render(RenderLoopStats *stats) const {
    RenderLoopStats local;
    return job_->render(/*aovs=*/true, stats ? *stats : local);
}

RayEstimate TestRenderer::evalRay(const Ray &ray, int samples, uint64_t seed) const {
    // Fixed chunks, each with its own thread state, summed in order: deterministic.
    constexpr int kChunks = 64;
    struct Sums {
        RGB L, L2, direct, indirect, emission, background;
    };
    std::vector<Sums> chunks(kChunks);
    tbb::parallel_for(0, kChunks, [&](int c) {
        ThreadState ts = integrator().makeThreadState();
        Sums &s = chunks[size_t(c)];
        for (int i = c; i < samples; i += kChunks) {
            Rng rng(seed, 0x7e57'0000ULL, uint64_t(i));
            const RadianceSample r = integrator().Li(ray, rng, ts);
            s.L += r.L;
            s.L2 += r.L * r.L;
            s.direct += r.direct;
            s.indirect += r.indirect;
            s.emission += r.emission;
            s.background += r.background;
        }
    });
    Sums total;
    for (const Sums &s : chunks) {
        total.L += s.L;
        total.L2 += s.L2;
        total.direct += s.direct;
        total.indirect += s.indirect;
        total.emission += s.emission;
        total.background += s.background;
    }
    RayEstimate e;
    e.samples = samples;
    const double n = std::max(1, samples);
    e.mean = total.L / n;
    for (int c = 0; c < 3; ++c) {
        const double var = std::max(0.0, total.L2[c] / n - e.mean[c] * e.mean[c]);
        e.stdError[c] = std::sqrt(var / std::max(1.0, n - 1));
    }
    e.direct = total.direct / n;
    e.indirect = total.indirect / n;
    e.emission = total.emission / n;
    e.background = total.background / n;
    return e;
}

SceneDesc withIntegrator(SceneDesc desc, RenderSettings::Integrator integrator) {
    desc.render.integrator = integrator;
    return desc;
}

// ---------------------------------------------------------------------------------------------
// Image statistics
// ---------------------------------------------------------------------------------------------

ImageStats imageStats(const Image &img) {
    ImageStats s;
    s.min = kInfinity;
    s.max = -kInfinity;
    double sum = 0;
    size_t count = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const double v = img.pixel(x, y)[c];
                sum += v;
                s.min = std::min(s.min, v);
                s.max = std::max(s.max, v);
                ++count;
            }
    s.mean = count ? sum / double(count) : 0.0;
    return s;
}

double relMSE(const Image &x, const Image &ref, double eps) {
    if (x.width != ref.width || x.height != ref.height) throw std::runtime_error("relMSE: sizes differ");
    double sum = 0;
    size_t count = 0;
    for (int py = 0; py < x.height; ++py)
        for (int px = 0; px < x.width; ++px)
            for (int c = 0; c < 3; ++c) {
                const double a = x.pixel(px, py)[c], r = ref.pixel(px, py)[c];
                sum += (a - r) * (a - r) / (r * r + eps);
                ++count;
            }
    return count ? sum / double(count) : 0.0;
}

double pixelValue(const Image &img, int x, int y) {
    const float *p = img.pixel(x, y);
    return (double(p[0]) + p[1] + p[2]) / 3.0;
}

}  // namespace vdbp::test
