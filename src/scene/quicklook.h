// vdb_photon — `vdb_photon render FILE.vdb`: a scene built around a bare VDB file.
//
// The camera looks at the active voxels' bounds from the front (−Z towards +Z for Y-up,
// −Y towards +Y for Z-up), framing them with a margin; a key light from the upper left and a
// dim environment light the smoke. The density grid is `density` if present, else the first
// float fog volume (with --levelset-as-fog, VdbReadPolicy::levelSetAsFog, then a level set); a
// `flame` grid is used as emission when present. A density grid without active voxels is
// framed as a unit cube at the origin (with a warning): the image shows only the sky.
#pragma once

#include "scene/scene_desc.h"

#include <string>

namespace vdbp {

/// @param up 'y' or 'z': the file's up axis (Blender caches are Z-up).
/// @throw vdbp::Error(kExitBadInput) as readGridInfo(), or when no grid can be the density
///        (the message lists the grids, and names --levelset-as-fog when one is a level set).
SceneDesc quickLookScene(const std::string &vdbFile, char up, int width, int height);

}  // namespace vdbp
