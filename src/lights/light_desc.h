// vdb_photon — a light as the scene file describes it.
//
// A plain description filled by scene/scene_loader.cpp from the JSON scene file (or built by the
// quick-look path for a bare .vdb); scene/scene_desc.h gathers them into SceneDesc. Every field's
// key, default and units are documented in docs/scene-format.md; keep the two in step.
#pragma once

#include "core/math.h"

#include <string>

namespace vdbp {

struct LightDesc {
    enum class Type { Directional, Point, Spot, Quad, Environment };
    Type type = Type::Directional;
    Vec3 direction{0, -1, 0};    ///< directional/spot: the direction light travels
    Vec3 position{0, 0, 0};      ///< point/spot
    RGB irradiance{1.0};         ///< directional, W/m^2 on a surface facing the light
    RGB intensity{1.0};          ///< point/spot, W/sr
    double coneAngleDeg = 30.0;  ///< spot: half-angle where the light reaches zero
    double falloffAngleDeg = 5.0;///< spot: width of the smooth falloff inside the cone
    Vec3 corner{0, 0, 0}, edgeU{1, 0, 0}, edgeV{0, 0, 1};  ///< quad
    RGB radiance{1.0};           ///< quad/environment, W/(m^2 sr)
    bool visible = true;         ///< environment/quad: seen by camera rays
    std::string keyPath;         ///< "lights[1]"
};

}  // namespace vdbp
