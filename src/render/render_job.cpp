#include "render/render_job.h"

#include <utility>

namespace vdbp {

std::vector<Photon> tracePhotons(const Scene &scene, const RenderSettings &st, PhotonPassStats &stats,
                                 const std::function<void(uint64_t, uint64_t)> &progress,
                                 SurfacePhotonLists *surfacePhotons) {
    const Media &media = scene.media();
    const SurfaceScene *surfaces = scene.surfaces();
    std::vector<const Light *> lights;
    std::vector<bool> storeFirst;
    // The final gather's far ends read every light's first scattering from the map (the gather
    // is then on unless set off: RenderSettings::finalGatherOn, which needs no photon pass).
    const bool allFirst = st.finalGatherDirectByPhotons && st.finalGatherOn(-1, media.hasEmission(), false,
                                                                     surfaces != nullptr);
    const bool envByPhotons = st.environmentByPhotonsOn(hasNonEnvironmentLight(scene.lights()));
    for (const auto &l : scene.lights()) {
        lights.push_back(l.get());
        storeFirst.push_back(allFirst || (envByPhotons && l->isEnvironment()));
    }
    PhotonTracer tracer(media, lights, scene.emitter(), st.maxBounces, storeFirst);
    tracer.setStoreProbability(st.photonStoreProbability.value_or(0.0));  // 0: "auto"
    tracer.setSobol(st.photonSobol);
    if (surfaces) {
        // Distant lights' photons start outside every bounded surface (the lights were
        // prepared with the lit bounds only, which leave the occluders out).
        Box3 all = surfaces->bounds(), lit = surfaces->litBounds();
        all.extend(media.bounds());
        lit.extend(media.bounds());
        const double pullBack = all.empty() || lit.empty() ? 0.0
                                : all.extent().length() + (all.center() - lit.center()).length();
        tracer.setSurfaces(surfaces, pullBack);
    }
    // render.photons is the stored budget (photons/photon_tracer.h).
    return tracer.traceStored(uint64_t(st.photons), st.seed, stats, progress, surfacePhotons);
}

RenderJob::RenderJob(const SceneDesc &desc, const Mat3 &xyzToRendering)
    : scene_(Scene::load(desc, xyzToRendering)) {}

RenderJob::~RenderJob() = default;

void RenderJob::tracePhotons(const Progress &progress) {
    photons_ = vdbp::tracePhotons(*scene_, settings(), photonStats_, progress,
                                  scene_->surfaces() ? &surfacePhotons_ : nullptr);
    multipleShare_ = photonStats_.multipleScatteringShare();
    indexed_ = false;
}

void RenderJob::usePhotons(std::vector<Photon> photons, double multipleScatteringShare,
                           const PhotonPassStats &stats) {
    photons_ = std::move(photons);
    surfacePhotons_ = SurfacePhotonLists{};
    multipleShare_ = multipleScatteringShare;
    photonStats_ = stats;
    indexed_ = false;
}

std::vector<Photon> RenderJob::takePhotons() { return std::exchange(photons_, {}); }

void RenderJob::indexPhotons() {
    const Vec3 origin = scene_->photonOrigin();
    photonMap_ = PhotonMap(std::move(photons_), origin);
    photonMap_.setMultipleScatteringShare(multipleShare_);
    photons_ = {};
    causticMap_ = SurfacePhotonMap(std::move(surfacePhotons_.caustic), origin);
    globalMap_ = SurfacePhotonMap(std::move(surfacePhotons_.global), origin);
    surfacePhotons_ = SurfacePhotonLists{};
    indexed_ = true;
}

void RenderJob::prepare() {
    integrator_.reset();
    view_ = std::make_unique<SceneView>(SceneView{scene_->media(), scene_->lights(), photonMap(), settings(),
                                                  scene_->surfaces(), &causticMap_, &globalMap_});
    integrator_ = createIntegrator(*view_);
}

Image RenderJob::render(bool aovs, RenderLoopStats &stats, const Progress &progress,
                        const PixelWindow *window) const {
    return renderImage(scene_->camera(), *integrator_, settings(), aovs, stats, progress, window);
}

}  // namespace vdbp
