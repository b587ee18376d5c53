// vdb_photon — the loaded scene: the lifecycle's step "load" (render/render_job.h runs the rest).
//
// Scene::load reads every grid the description names (only those), builds the media with their
// majorant grid, the lights (prepared with the media bounds) and the volume emitter.
#pragma once

#include "color/mat3.h"
#include "film/camera.h"
#include "lights/light.h"
#include "media/media.h"
#include "photons/photon_map.h"
#include "photons/volume_emitter.h"
#include "scene/scene_desc.h"
#include "surfaces/surface_scene.h"

#include <memory>
#include <vector>

namespace vdbp {

class Scene {
public:
    /// `xyzToRendering` takes CIE XYZ to the rendering space (blackbody emission; ColorManager::xyzTo).
    /// @throw vdbp::Error naming the file, grid or key on bad input.
    static std::unique_ptr<Scene> load(const SceneDesc &desc,
                                       const Mat3 &xyzToRendering = kXyzToAcescg);

    const SceneDesc &desc() const { return desc_; }
    const Camera &camera() const { return camera_; }
    const Media &media() const { return media_; }
    const std::vector<std::unique_ptr<Light>> &lights() const { return lights_; }
    const VolumeEmitter *emitter() const { return emitter_.get(); }
    /// The surfaces' Embree scene; null when the scene has no surfaces.
    const SurfaceScene *surfaces() const { return surfaces_.get(); }
    /// Whether pass 1 can contribute: something scatters and something emits light into it.
    bool needsPhotons() const;
    /// Whether these settings run pass 1 (photon integrator, photons > 0, needsPhotons()).
    bool runsPhotonPass(const RenderSettings &st) const;
    /// What the stored photons' positions are relative to (pass it to PhotonMap).
    Vec3 photonOrigin() const { return vdbp::photonOrigin(media_.bounds()); }

private:
    explicit Scene(const SceneDesc &desc) : desc_(desc), camera_(desc.camera) {}
    SceneDesc desc_;
    Camera camera_;
    Media media_;
    std::vector<std::unique_ptr<Light>> lights_;
    std::unique_ptr<VolumeEmitter> emitter_;
    std::unique_ptr<SurfaceScene> surfaces_;
};

}  // namespace vdbp
