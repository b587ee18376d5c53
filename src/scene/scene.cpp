#include "scene/scene.h"

#include "core/log.h"
#include "core/memory.h"
#include "io/vdb_reader.h"

namespace vdbp {

std::unique_ptr<Scene> Scene::load(const SceneDesc &desc, const Mat3 &xyzToRendering) {
    std::unique_ptr<Scene> scene(new Scene(desc));

    // Volumes: read only the grids the scene names.
    std::vector<std::unique_ptr<GridMedium>> volumes;
    for (const VolumeDesc &v : desc.volumes) {
        // One read of the file for all of the volume's grids (one sandbox child).
        const bool withEmission = v.emission.mode != EmissionDesc::Mode::None;
        const bool withMask = withEmission && !v.emission.densityMask.empty();
        std::vector<ScalarGridRequest> wanted = {{v.densityGrid, v.keyPath + ".density_grid"}};
        if (withEmission) wanted.push_back({v.emission.grid, v.keyPath + ".emission.grid"});
        if (withMask) wanted.push_back({v.emission.densityMask, v.keyPath + ".emission.density_mask"});
        std::vector<ScalarGrid> grids = readScalarGrids(v.file, wanted);
        const ScalarGrid &density = grids[0];
        if (density.invalidValues)
            warn(v.file, ": grid '", v.densityGrid, "': ", density.invalidValues,
                 " NaN, infinite or negative values read as 0");
        verbose("read ", v.file, ": grid '", v.densityGrid, "' (", density.grid->activeVoxelCount(),
                " active voxels)");
        openvdb::FloatGrid::Ptr emission;
        if (withEmission) {
            const ScalarGrid &e = grids[1];
            if (e.invalidValues)
                warn(v.file, ": grid '", v.emission.grid, "': ", e.invalidValues,
                     " NaN, infinite or negative values read as 0");
            verbose("read ", v.file, ": grid '", v.emission.grid, "' (", e.grid->activeVoxelCount(),
                    " active voxels)");
            emission = e.grid;
        }
        openvdb::FloatGrid::Ptr mask;
        if (withMask) {
            verbose("read ", v.file, ": grid '", v.emission.densityMask, "' (density mask)");
            mask = grids[2].grid;
        }
        if (density.grid->activeVoxelCount() == 0)
            warn(v.file, ": grid '", v.densityGrid, "' is empty");
        std::shared_ptr<const BlackbodyTable> table;
        if (v.emission.mode == EmissionDesc::Mode::Blackbody) {
            BlackbodyTable::Options bo;
            bo.xyzToRgb = xyzToRendering;
            bo.intensity = v.emission.physicalIntensity ? BlackbodyIntensity::Physical
                                                        : BlackbodyIntensity::Normalized;
            bo.cutoffK = v.emission.cutoffK;
            table = std::make_shared<const BlackbodyTable>(bo);
        }
        volumes.push_back(std::make_unique<GridMedium>(v, density.grid, emission, mask, table));
        if (const uint64_t dense = volumes.back()->denseCopyBytes())
            verbose(v.file, ": lookups read dense copies of ", volumes.back()->denseCopyCount(), " of its ",
                    1 + (emission ? 1 : 0) + (mask ? 1 : 0), " grids (", formatBytes(dense), ")");
        else
            verbose(v.file, ": lookups read the VDB trees (over the dense copies' size or memory budget)");
    }
    scene->media_ = Media(std::move(volumes));

    // Surfaces: one Embree scene, only when there are any.
    Box3 lit = scene->media_.bounds();
    if (!desc.surfaces.empty()) {
        scene->surfaces_ = std::make_unique<SurfaceScene>(desc.surfaces);
        lit.extend(scene->surfaces_->litBounds());
        verbose("surfaces: ", desc.surfaces.size(), " in one Embree scene");
    }

    // Lights, prepared with the bounds their photons must reach (the media and the bounded
    // surfaces that are not occluders: photons meeting an occluder are lost anyway); they emit
    // only towards them (lights/light.h, "Aiming"). A plane that is not an occluder reflects
    // light back into the media from all of its extent, so with one, lights at a finite distance
    // emit everywhere (unbounded bounds); distant lights' photons cover the bounded part only,
    // as their disk always did.
    Box3 everywhere;
    everywhere.lo = Vec3(-kInfinity, -kInfinity, -kInfinity);
    everywhere.hi = Vec3(kInfinity, kInfinity, kInfinity);
    const bool unboundedLit = scene->surfaces_ && scene->surfaces_->hasUnboundedLit();
    for (const LightDesc &l : desc.lights) {
        scene->lights_.push_back(createLight(l));
        Light &light = *scene->lights_.back();
        light.prepare(unboundedLit && !light.isDistant() ? everywhere : lit);
    }
    if (scene->media_.hasEmission()) {
        scene->emitter_ = std::make_unique<VolumeEmitter>(scene->media_);
        if (scene->emitter_->empty()) scene->emitter_.reset();
    }
    return scene;
}

bool Scene::runsPhotonPass(const RenderSettings &st) const {
    return st.integrator == RenderSettings::Integrator::Photon && st.photons > 0 && needsPhotons();
}

bool Scene::needsPhotons() const {
    const bool scatters = !media_.empty() && media_.hasScattering();
    if (!scatters && !(surfaces_ && surfaces_->hasDiffuse())) return false;
    // A light's power is what it sends towards the media and the lit surfaces: 0 for a spot
    // pointing away from them, whose photons could store nothing.
    for (const auto &l : lights_)
        if (!l->power().isBlack()) return true;
    return emitter_ != nullptr;
}

}  // namespace vdbp
