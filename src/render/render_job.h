// vdb_photon — one frame's render as a library: the lifecycle every caller shares.
//
//   load → pass 1 (photons traced, or given from a photon-map file) → index → prepare → pass 2
//
// RenderJob runs those steps one call each, so that the CLI can time them, log them and check
// memory between them, and tests and benchmarks run exactly what `vdb_photon render` runs. It
// keeps alive everything the integrator refers to (the integrator holds its SceneView, which
// holds references to the scene, the photon maps and the settings). Writing the image is the
// caller's (cli/output.h: EXR and PNG with metadata).
//
// tracePhotons is pass 1 for a loaded scene: which lights' photons are stored from their first
// scattering (those pass 2 leaves to the map), the surfaces' pull-back for distant lights, and
// the stored budget (photons/photon_tracer.h).
#pragma once

#include "integrators/integrator.h"
#include "integrators/renderer.h"
#include "photons/photon_map.h"
#include "photons/photon_tracer.h"
#include "photons/surface_photon_map.h"
#include "scene/scene.h"

#include <functional>
#include <memory>
#include <vector>

namespace vdbp {

/// Pass 1 of `scene` with settings `st`: stores about st.photons photons, emitting as many as
/// that takes (PhotonTracer::traceStored; the index is PhotonMap's). Lights that pass 2 leaves to
/// the photons (the environment when st.environmentByPhotonsOn(), every light with
/// final_gather_direct "photons") have their photons stored from the first scattering. Photons
/// stored on diffuse surfaces go to `surfacePhotons` (dropped when null).
std::vector<Photon> tracePhotons(const Scene &scene, const RenderSettings &st, PhotonPassStats &stats,
                                 const std::function<void(uint64_t, uint64_t)> &progress,
                                 SurfacePhotonLists *surfacePhotons = nullptr);

class RenderJob {
public:
    using Progress = std::function<void(uint64_t done, uint64_t total)>;

    /// Step "load": Scene::load (`xyzToRendering`: CIE XYZ to the rendering space).
    /// @throw vdbp::Error naming the file, grid or key on bad input.
    explicit RenderJob(const SceneDesc &desc, const Mat3 &xyzToRendering = kXyzToAcescg);
    ~RenderJob();
    RenderJob(const RenderJob &) = delete;
    RenderJob &operator=(const RenderJob &) = delete;

    const Scene &scene() const { return *scene_; }
    const RenderSettings &settings() const { return scene_->desc().render; }
    /// Whether pass 1 runs: the photon integrator, photons > 0, and something to scatter light
    /// into the media or onto diffuse surfaces (Scene::runsPhotonPass).
    bool runsPhotonPass() const { return scene_->runsPhotonPass(settings()); }

    /// Step "pass 1": traces the photons (tracePhotons; surface photons too with surfaces).
    /// `progress` gets (photons emitted so far, photons to emit).
    void tracePhotons(const Progress &progress = {});
    /// Step "pass 1" from elsewhere (`render --photon-map`): the volume photons, positions
    /// relative to scene().photonOrigin(), and their pass's multiple-scattering share
    /// (PhotonPassStats::multipleScatteringShare; −1 when not known).
    void usePhotons(std::vector<Photon> photons, double multipleScatteringShare, const PhotonPassStats &stats);
    /// The photons of pass 1 before they are indexed, taken out (`vdb_photon photons` writes them).
    std::vector<Photon> takePhotons();
    /// Step "index": the kd-trees over pass 1's photons (and the surface maps').
    void indexPhotons();
    /// Step "prepare": the integrator over the scene and the indexed maps (after indexPhotons
    /// when pass 1 ran; the photon integrator's per-frame tables are built here).
    void prepare();
    /// Step "pass 2": renderImage with the scene's camera and settings.
    Image render(bool aovs, RenderLoopStats &stats, const Progress &progress = {},
                 const PixelWindow *window = nullptr) const;

    const PhotonPassStats &photonStats() const { return photonStats_; }
    /// The indexed volume photon map; null unless pass 1 ran and indexPhotons was called.
    const PhotonMap *photonMap() const { return indexed_ ? &photonMap_ : nullptr; }
    const SurfacePhotonMap &causticPhotons() const { return causticMap_; }
    const SurfacePhotonMap &globalPhotons() const { return globalMap_; }
    /// After prepare().
    const Integrator &integrator() const { return *integrator_; }

private:
    std::unique_ptr<Scene> scene_;
    PhotonPassStats photonStats_;
    double multipleShare_ = -1;
    std::vector<Photon> photons_;        ///< pass 1's volume photons until indexPhotons
    SurfacePhotonLists surfacePhotons_;  ///< pass 1's surface photons until indexPhotons
    bool indexed_ = false;
    PhotonMap photonMap_;
    SurfacePhotonMap causticMap_, globalMap_;
    std::unique_ptr<SceneView> view_;
    std::unique_ptr<Integrator> integrator_;
};

}  // namespace vdbp
