// vdb_photon tests — building small analytic scenes and rendering them in-process.
//
// What src/cli/cmd_render.cpp does, step by step, without the command line:
//   write grids to a temporary .vdb (makeCubeGrid, writeVdb) → describe the scene (SceneDesc
//   helpers below) → TestRenderer: Scene::load → photon pass when the photon integrator needs
//   it (PhotonTracer + PhotonMap) → createIntegrator → renderImage / evalRay.
//
// Geometry of a cube grid: n³ voxels with index 0..n-1, world voxel size `voxel`, translated so
// that the voxel centres are symmetric about `center`. Lookups are trilinear, so the density is
// constant over the inner (n-1)·voxel and falls linearly to 0 over one voxel on each side; the
// integral along any axis-parallel line through the plateau is exactly n·voxel·value. That is
// the "thickness" d every analytic test uses (cubeThickness).
#pragma once

#include "film/image.h"
#include "integrators/integrator.h"
#include "integrators/renderer.h"
#include "media/media.h"
#include "photons/photon_map.h"
#include "render/render_job.h"
#include "scene/scene.h"
#include "scene/scene_desc.h"

#include <openvdb/openvdb.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vdbp::test {

// ---------------------------------------------------------------------------------------------
// Temporary files
// ---------------------------------------------------------------------------------------------

/// @brief A fresh directory under the system temp dir (`vdbp_test_XXXXXX`), removed with
/// everything in it when the object dies.
class TempDir {
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir &) = delete;
    TempDir &operator=(const TempDir &) = delete;
    /// Path of `name` inside the directory (the file is not created).
    std::string file(const std::string &name) const;
    const std::filesystem::path &path() const { return path_; }

private:
    std::filesystem::path path_;
};

// ---------------------------------------------------------------------------------------------
// Grids
// ---------------------------------------------------------------------------------------------

/// Value of voxel (i, j, k), each in 0..n-1; values <= 0 leave the voxel inactive.
using VoxelFn = std::function<float(int i, int j, int k)>;

/// @brief A fog-volume cube of n³ voxels of one value (filled as active tiles where the
/// box covers whole leaves, which exercises the tile paths), see the file comment for geometry.
/// @param pad extra voxels of the same value on every side, outside the n³ cube, with the same
///        transform (e.g. an emission grid that covers the density's trilinear fringe).
openvdb::FloatGrid::Ptr makeCubeGrid(const std::string &name, int n, double voxel, float value,
                                     const Vec3 &center = Vec3(0, 0, 0), int pad = 0);
/// @brief A box of dims[0]×dims[1]×dims[2] voxels of one value with (possibly anisotropic)
/// voxel edges `voxel`, centred on `center` like a cube grid: along axis a the density
/// integrates to dims[a]·voxel[a]·value. A box that is thin along the ray's axis in voxels
/// (many small voxels along x) makes the trilinear fringe a negligible part of the path.
openvdb::FloatGrid::Ptr makeBoxGrid(const std::string &name, const openvdb::Coord &dims,
                                    const Vec3 &voxel, float value, const Vec3 &center = Vec3(0, 0, 0));
/// A cube of n³ voxels whose values come from `f` (voxel by voxel).
openvdb::FloatGrid::Ptr makeCubeGrid(const std::string &name, int n, double voxel,
                                     const VoxelFn &f, const Vec3 &center = Vec3(0, 0, 0));

/// A smooth blob: a cube grid of n³ voxels centred on the origin whose density falls from 1 at
/// the centre as 1 − |p|²/radius², zero outside the radius (the multiple-scattering scene of
/// the photon-vs-path, convergence and invariance tests).
openvdb::FloatGrid::Ptr makeBlobGrid(const std::string &name, int n, double voxel, double radius);

/// The integral of the trilinear density of a cube grid of value 1 along an axis line through
/// its plateau: n·voxel.
inline double cubeThickness(int n, double voxel) { return n * voxel; }
/// World position of voxel (i, j, k) of a cube grid built with the same n, voxel and center.
Vec3 cubeVoxelCenter(int n, double voxel, const Vec3 &center, int i, int j, int k);

/// Writes the grids to `path` (initialises OpenVDB first).
void writeVdb(const std::string &path, const openvdb::GridPtrVec &grids);

// ---------------------------------------------------------------------------------------------
// Scene descriptions
// ---------------------------------------------------------------------------------------------

/// A volume reading grid "density" of `file`, with the given coefficients.
VolumeDesc volumeDesc(const std::string &file, const RGB &sigmaA, const RGB &sigmaS,
                      double g = 0.0, const std::string &densityGrid = "density");
/// Colour emission from grid `grid` of the volume's file: Le = color·scale·grid.
void setColorEmission(VolumeDesc &v, const std::string &grid, const RGB &color, double scale = 1);

LightDesc environmentLight(const RGB &radiance, bool visible = true);
LightDesc directionalLight(const Vec3 &direction, const RGB &irradiance);
LightDesc pointLight(const Vec3 &position, const RGB &intensity);
LightDesc spotLight(const Vec3 &position, const Vec3 &direction, const RGB &intensity,
                    double coneDeg, double falloffDeg);
LightDesc quadLight(const Vec3 &corner, const Vec3 &edgeU, const Vec3 &edgeV, const RGB &radiance,
                    bool visible = true);

CameraDesc camera(const Vec3 &position, const Vec3 &lookAt, double fovDeg, int width, int height,
                  const Vec3 &up = Vec3(0, 1, 0));

/// Builds a Media directly from grids in memory (no file, no Scene): for media unit tests.
/// Each VolumeDesc's file is only used for messages.
Media makeMedia(const std::vector<std::pair<VolumeDesc, openvdb::FloatGrid::Ptr>> &volumes);

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

/// @brief Mean and standard error of independent estimates of one camera ray's radiance.
struct RayEstimate {
    RGB mean, stdError;                       ///< of L
    RGB direct, indirect, emission, background; ///< means of the parts
    int samples = 0;
};

/// @brief A scene loaded, prepared (photon pass when needed) and ready to render: the steps of
/// `vdb_photon render` (render/render_job.h), with shorthands for tests.
class TestRenderer {
public:
    /// @throw vdbp::Error from Scene::load.
    explicit TestRenderer(const SceneDesc &desc);
    ~TestRenderer();

    /// renderImage with the scene's camera and settings (AOVs included); `stats` gets the render
    /// loop's statistics (time, work counts) when given.
    Image render(RenderLoopStats *stats = nullptr) const;
    /// `samples` independent estimates of L along `ray` (streams keyed by seed and sample).
    RayEstimate evalRay(const Ray &ray, int samples, uint64_t seed = 1) const;

    const Scene &scene() const { return job_->scene(); }
    const RenderSettings &settings() const { return job_->settings(); }
    /// Null unless the photon pass ran.
    const PhotonMap *photonMap() const { return job_->photonMap(); }
    /// The photon pass's statistics (photons emitted and stored; zeros without a pass).
    const PhotonPassStats &photonStats() const { return job_->photonStats(); }
    const SurfacePhotonMap &causticPhotons() const { return job_->causticPhotons(); }
    const SurfacePhotonMap &globalPhotons() const { return job_->globalPhotons(); }
    const Integrator &integrator() const { return job_->integrator(); }

private:
    std::unique_ptr<RenderJob> job_;
};

/// A copy of `desc` rendering with the other integrator / settings (convenience for tests that
/// compare integrators on one scene).
SceneDesc withIntegrator(SceneDesc desc, RenderSettings::Integrator integrator);

// ---------------------------------------------------------------------------------------------
// Image statistics (over the R, G, B channels of every pixel)
// ---------------------------------------------------------------------------------------------

struct ImageStats {
    double mean = 0, min = 0, max = 0;
};
ImageStats imageStats(const Image &img);
/// mean over pixels and channels of (x − ref)² / (ref² + eps).
double relMSE(const Image &x, const Image &ref, double eps = 0.01);
/// Average of the R, G, B values of pixel (x, y).
double pixelValue(const Image &img, int x, int y);

}  // namespace vdbp::test
