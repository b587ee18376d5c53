#include "scene/quicklook.h"

#include "core/error.h"
#include "core/log.h"
#include "io/vdb_reader.h"

#include <cmath>

namespace vdbp {

namespace {

bool isScalar(const GridInfo &g) { return g.type == "float" || g.type == "double"; }
bool isLevelSet(const GridInfo &g) { return g.gridClass == "level set"; }

/// The grid to render as density: a scalar fog volume named `density`, else the first scalar
/// fog volume; with `levelSetAsFog`, then a level set named `density`, else the first one.
const GridInfo *chooseDensity(const std::vector<GridInfo> &grids, bool levelSetAsFog) {
    for (bool levelSets : {false, true}) {
        if (levelSets && !levelSetAsFog) break;
        const GridInfo *first = nullptr;
        for (const GridInfo &g : grids) {
            if (!isScalar(g) || isLevelSet(g) != levelSets) continue;
            if (g.name == "density") return &g;
            if (!first) first = &g;
        }
        if (first) return first;
    }
    return nullptr;
}

/// The world box to frame: the grid's active voxels, or a unit cube at the origin when the grid
/// has none (or its box is degenerate or not finite, as on a damaged transform).
void frameBox(const std::string &vdbFile, const GridInfo &g, Vec3 &lo, Vec3 &hi) {
    lo = g.worldMin;
    hi = g.worldMax;
    bool usable = !g.empty();
    for (int c = 0; c < 3; ++c)
        usable = usable && std::isfinite(lo[c]) && std::isfinite(hi[c]) && hi[c] - lo[c] > 0 &&
                 std::isfinite(hi[c] - lo[c]);
    if (usable) return;
    warn(vdbFile, ": grid '", g.name, "' ",
         g.empty() ? "has no active voxels" : "has an unusable bounding box",
         "; the quick look frames a unit cube at the origin");
    lo = Vec3(-0.5, -0.5, -0.5);
    hi = Vec3(0.5, 0.5, 0.5);
}

}  // namespace

SceneDesc quickLookScene(const std::string &vdbFile, char up, int width, int height) {
    const std::vector<GridInfo> grids = readGridInfo(vdbFile);
    const GridInfo *density = chooseDensity(grids, vdbReadPolicy().levelSetAsFog);
    const GridInfo *flame = nullptr;
    for (const GridInfo &g : grids)
        if (isScalar(g) && !isLevelSet(g) && g.name == "flame" && !g.empty()) flame = &g;
    if (!density) {
        std::string names, levelSet;
        for (const GridInfo &g : grids) {
            const std::string shown = "'" + g.name + "'";
            names += (names.empty() ? "" : ", ") + shown + " (" + g.type + ", " + g.gridClass + ")";
            if (isScalar(g) && isLevelSet(g) && levelSet.empty()) levelSet = shown;
        }
        throw inputError(vdbFile, "no float fog-volume grid to render (" +
                                      (grids.empty() ? "the file holds no grids" : "grids: " + names) +
                                      ")" +
                                      (levelSet.empty() ? std::string()
                                                        : "; grid " + levelSet +
                                                              " is a level set: render it as a "
                                                              "fog volume with --levelset-as-fog"));
    }

    SceneDesc d;
    d.path = "";
    VolumeDesc v;
    v.file = v.fileKey = vdbFile;
    v.densityGrid = density->name;
    v.keyPath = "volumes[0]";
    v.sigmaA = RGB(0.5);
    v.sigmaS = RGB(4.0);
    v.phaseG = 0.3;
    if (flame) {
        v.emission.mode = EmissionDesc::Mode::Color;
        v.emission.grid = flame->name;
        v.emission.color = RGB(1.0, 0.45, 0.12);
        v.emission.scale = 8.0;
    }
    // Scale extinction so the densest voxel gives ~10 mean free paths over the box's size.
    Vec3 lo, hi;
    frameBox(vdbFile, *density, lo, hi);
    const Vec3 ext = hi - lo;
    const double size = std::max({ext.x(), ext.y(), ext.z(), 1e-6});
    v.densityScale = 2.0 / size;
    d.volumes.push_back(v);

    // Camera: in front of the box, vertical fov 40°, far enough to frame the box's diagonal.
    const Vec3 center = (lo + hi) * 0.5;
    const double radius = 0.5 * ext.length();
    const double dist = radius / std::tan(0.5 * 40.0 * kPi / 180.0) * 1.1;
    d.camera.fovDeg = 40.0;
    d.camera.width = width;
    d.camera.height = height;
    d.camera.lookAt = center;
    if (up == 'z') {
        d.camera.up = Vec3(0, 0, 1);
        d.camera.position = center + Vec3(0, -dist, 0.15 * dist);
    } else {
        d.camera.up = Vec3(0, 1, 0);
        d.camera.position = center + Vec3(0, 0.15 * dist, dist);
    }

    // Key light from the upper left-front, plus a dim sky.
    LightDesc key;
    key.type = LightDesc::Type::Directional;
    key.direction = up == 'z' ? Vec3(0.5, 0.6, -0.62) : Vec3(0.5, -0.62, -0.6);
    key.direction.normalize();
    key.irradiance = RGB(3.0);
    key.keyPath = "lights[0]";
    d.lights.push_back(key);
    LightDesc sky;
    sky.type = LightDesc::Type::Environment;
    sky.radiance = RGB(0.03, 0.04, 0.06);
    sky.visible = true;
    sky.keyPath = "lights[1]";
    d.lights.push_back(sky);
    return d;
}

}  // namespace vdbp
