// vdb_photon — the camera as the scene file describes it.
//
// A plain description filled by scene/scene_loader.cpp from the JSON scene file (or built by the
// quick-look path for a bare .vdb); scene/scene_desc.h gathers them into SceneDesc. Every field's
// key, default and units are documented in docs/scene-format.md; keep the two in step.
#pragma once

#include "core/math.h"

namespace vdbp {

struct CameraDesc {
    Vec3 position{0, 0, 5};
    Vec3 lookAt{0, 0, 0};
    Vec3 up{0, 1, 0};
    double fovDeg = 40.0;   ///< vertical field of view, degrees
    int width = 512, height = 512;
};

}  // namespace vdbp
