// vdb_photon — `vdb_photon render FILE.vdb`: a scene built around a bare VDB file.
//
// The camera looks at the active voxels' bounds from the front (−Z towards +Z for Y-up,
// −Y towards +Y for Z-up), framing them with a margin; a key light from the upper left and a
// dim environment light the smoke. The density grid is `density` if present, else the first
// float fog volume; a `flame` or `temperature` grid is used as emission when present.
#pragma once

#include "scene/scene_desc.h"

#include <string>

namespace vdbp {

/// @param up 'y' or 'z': the file's up axis (Blender caches are Z-up).
SceneDesc quickLookScene(const std::string &vdbFile, char up, int width, int height);

}  // namespace vdbp
