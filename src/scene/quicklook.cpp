#include "scene/quicklook.h"

#include "core/error.h"
#include "io/vdb_reader.h"

namespace vdbp {

SceneDesc quickLookScene(const std::string &vdbFile, char up, int width, int height) {
    const std::vector<GridInfo> grids = readGridInfo(vdbFile);
    const GridInfo *density = nullptr, *flame = nullptr, *temperature = nullptr;
    for (const GridInfo &g : grids) {
        const bool scalar = g.type == "float" || g.type == "double";
        if (!scalar || g.gridClass == "level set") continue;
        if (g.name == "density") density = &g;
        if (g.name == "flame" && !g.empty()) flame = &g;
        if (g.name == "temperature" && !g.empty()) temperature = &g;
    }
    if (!density)
        for (const GridInfo &g : grids)
            if ((g.type == "float" || g.type == "double") && g.gridClass != "level set") { density = &g; break; }
    if (!density) {
        std::string names;
        for (const GridInfo &g : grids) names += (names.empty() ? "'" : ", '") + g.name + "' (" + g.type + ", " + g.gridClass + ")";
        throw inputError(vdbFile, "no float fog-volume grid to render (grids: " + names + ")");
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
    Vec3 lo = density->worldMin, hi = density->worldMax;
    if (!(lo.x() <= hi.x())) { lo = Vec3(-1, -1, -1); hi = Vec3(1, 1, 1); }
    const Vec3 ext = hi - lo;
    const double size = std::max({ext.x(), ext.y(), ext.z(), 1e-6});
    v.densityScale = 2.0 / size;
    d.volumes.push_back(v);
    (void)temperature;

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
