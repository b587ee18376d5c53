// vdb_photon — a surface and its material as the scene file describes them.
//
// A plain description filled by scene/scene_loader.cpp from the JSON scene file (or built by the
// quick-look path for a bare .vdb); scene/scene_desc.h gathers them into SceneDesc. Every field's
// key, default and units are documented in docs/scene-format.md; keep the two in step.
#pragma once

#include "core/math.h"

#include <array>
#include <optional>
#include <string>

namespace vdbp {

/// A surface's material (src/surfaces/*_material.h).
struct MaterialDesc {
    enum class Type { Diffuse, Dielectric, Mirror, Occluder };
    Type type = Type::Diffuse;
    RGB albedo{0.8};             ///< diffuse reflectance, [0, 1]
    double ior = 1.5;            ///< dielectric: index of refraction inside (outside is 1)
};

/// One entry of "surfaces" (src/surfaces/*_shape.h).
struct SurfaceDesc {
    enum class Type { Mesh, Sphere, Quad, Plane };
    Type type = Type::Sphere;
    std::string file;            ///< mesh: resolved path (OBJ, PLY, anything assimp reads)
    std::string fileKey;         ///< mesh: as written in the scene (for messages)
    Vec3 center{0, 0, 0};        ///< sphere
    double radius = 1.0;         ///< sphere
    Vec3 corner{0, 0, 0}, edgeU{1, 0, 0}, edgeV{0, 0, 1};  ///< quad (two-sided)
    Vec3 point{0, 0, 0}, normal{0, 1, 0};                  ///< plane
    std::optional<std::array<double, 16>> transform;  ///< row-major, column vectors, like a volume's
    MaterialDesc material;
    std::string keyPath;         ///< "surfaces[0]"
};

}  // namespace vdbp
