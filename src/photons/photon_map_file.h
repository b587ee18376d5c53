// vdb_photon — photon-map files: pass 1 written once, reused by many renders (docs/farm.md).
//
// `vdb_photon photons SCENE.json -o F.photons` writes the stored photons of a frame; `render
// --photon-map F.photons` reads them instead of tracing its own, so the tiles or cameras of a
// frame share one photon pass. The image is bit for bit the one a render that traced its own
// photons gives: the same photons, in the same order, relative to the same origin.
//
// Layout (little-endian; kHeaderBytes of header, then the photons, then the checksum):
//
// | offset | bytes | field                                                              |
// |--------|-------|--------------------------------------------------------------------|
// | 0      | 8     | magic "VDBPPMAP"                                                   |
// | 8      | 4     | u32 format version (kPhotonMapVersion)                             |
// | 12     | 4     | u32 bytes per photon (18: photon.h — position 3 f32, power 3 bytes |
// |        |       | (3 × 5-bit mantissa, exponent byte), direction 3 bytes (2 × 12-bit |
// |        |       | octahedral)                                                        |
// | 16     | 8     | u64 byte-order mark 0x0102030405060708                             |
// | 24     | 64    | scene hash, ASCII, NUL-padded (scene/scene_hash.h photonSceneHash) |
// | 88     | 24    | f64 ×3 photon origin (positions are relative to it)                |
// | 112    | 8     | u64 photons stored (N)                                             |
// | 120    | 8     | u64 photons emitted                                                |
// | 128    | 8     | f64 seconds the pass took                                          |
// | 136    | 8     | f64 the pass's multiple-scattering share: of its scatterings in    |
// |        |       | the media, those after a photon's first (−1: not measured); the    |
// |        |       | final gather's "auto" (RenderSettings::finalGatherOn) reads it     |
// | 144    | 18·N  | the photons, in the order pass 1 stored them                       |
// | end−4  | 4     | u32 zlib crc32 of every byte before it                             |
#pragma once

#include "core/math.h"
#include "photons/photon.h"

#include <cstdint>
#include <string>
#include <vector>

namespace vdbp {

/// 4: the multiple-scattering share in the header (144 bytes); 3 had none (136); 3 and 4 hold
/// 18-byte photons (3-byte power, 12-bit octahedral direction); 2 had 20 (RGBE power, 16-bit
/// octahedral direction); 1 had 36 (3 f32 each). Another version is refused (exit 3).
constexpr uint32_t kPhotonMapVersion = 4;

/// @brief The contents of a photon-map file.
struct PhotonMapFile {
    uint32_t version = kPhotonMapVersion;
    std::string sceneHash;          ///< what the photons were traced for (≤ 63 characters)
    Vec3 origin{0, 0, 0};           ///< photon positions are relative to it
    uint64_t emitted = 0;
    double seconds = 0;
    double multipleScatteringShare = -1;  ///< PhotonPassStats::multipleScatteringShare
    std::vector<Photon> photons;
};

/// @brief Writes @p map to @p path atomically (temporary file + rename, like every output).
/// @throw vdbp::Error(kExitOutputFailure) naming the path.
void writePhotonMapFile(const std::string &path, const PhotonMapFile &map);

/// @brief Reads a photon-map file, checking magic, version, layout, size and checksum.
/// @throw vdbp::Error(kExitBadInput) naming the path and what is wrong (not a photon map,
///        another format version, truncated, checksum mismatch).
PhotonMapFile readPhotonMapFile(const std::string &path);

}  // namespace vdbp
