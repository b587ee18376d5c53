// vdb_photon_bench_micro — the scenes and point / ray sets its benchmark files share
// (bench_micro.cpp: media, photon tracing, Li; bench_micro_photons.cpp: the photon map).
// Defined in bench_micro.cpp.
#pragma once

#include "support/test_scenes.h"

#include "integrators/integrator.h"
#include "photons/photon_map.h"
#include "render/render_job.h"
#include "scene/scene.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace vdbp::bench {

constexpr size_t kSetSize = 4096;  ///< points / rays per set (cycled through)
constexpr uint64_t kSetSeed = 0xbe4c'0001ULL;
constexpr long long kScenePhotons = 200000;  ///< photons of each scene's own map (Li, estimate)

enum class Which { Procedural, Cloud };

/// A scene loaded and prepared once, as `vdb_photon render` does (render/render_job.h): media,
/// lights, its own photon map, both integrators, and the point and ray sets the benchmarks draw
/// from.
struct BenchScene {
    std::unique_ptr<test::TempDir> dir;  ///< holds the procedural .vdb while it is read
    std::unique_ptr<RenderJob> photonJob, pathJob;  ///< the photon and the path integrator
    const Scene *scene = nullptr;                   ///< photonJob's
    const PhotonMap *photons = nullptr;             ///< photonJob's
    RenderSettings photonSettings, pathSettings;
    const Integrator *photonLi = nullptr, *pathLi = nullptr;
    std::vector<Vec3> randomPoints;  ///< uniform in the media bounds
    std::vector<Vec3> densePoints;   ///< density-weighted (where collisions and gathers happen)
    std::vector<Vec3> rayPoints;     ///< consecutive half-voxel steps along rays (coherent)
    std::vector<Ray> rays;           ///< from a sphere around the bounds towards points inside
    std::vector<Ray> cameraRays;     ///< through random image positions
};

/// The grid's largest value (at least 1e-6): the bound for density-weighted rejection sampling.
double maxDensity(const GridMedium &g);

/// Each scene is made on first use, so a filtered run pays only for what it needs.
const BenchScene &scene(Which which);

}  // namespace vdbp::bench
