// vdb_photon — content hashes of a scene: what identifies a photon map and a rendered image.
//
// photonSceneHash() covers everything that changes pass 1's photons: the volumes (each .vdb's
// bytes, grids, coefficients, emission, transforms), the lights, the surfaces (shape, mesh
// bytes, transform, material: the photons follow mirrors and glass), the photon settings (photons,
// seed, max_bounces, environment_direct, photon_store_probability) and what the caller adds
// (the rendering space that converts blackbody emission, --levelset-as-fog). Not the camera,
// the resolution or pass 2's settings: one photon map serves every tile, crop and camera
// (docs/farm.md).
// imageHash() adds those, so that tiles of one render can be told from tiles of another.
#pragma once

#include "scene/scene_desc.h"

#include <cstdint>
#include <string>

namespace vdbp {

/// "crc32:<8 hex>:<size>" of a file's bytes (zlib's crc32).
/// @throw vdbp::Error(kExitBadInput) naming the file when it cannot be read.
std::string fileContentHash(const std::string &path);

/// FNV-1a 64 of a string, as 16 hex digits.
std::string fnv1a64Hex(const std::string &text);

/// "v1:<16 hex>": the hash of what changes the photons (see the file comment); `extra` is
/// caller state that changes them too ("rendering_space=ACEScg;levelset_as_fog=0").
std::string photonSceneHash(const SceneDesc &desc, const std::string &extra);

/// "v1:<16 hex>": photonSceneHash plus the camera and every render setting but the thread count;
/// `extra` as above plus what changes the written pixels (output colour space, half).
std::string imageHash(const SceneDesc &desc, const std::string &photonHash, const std::string &extra);

}  // namespace vdbp
