// vdb_photon — a stored volume photon.
#pragma once

#include "core/math.h"

namespace vdbp {

/// @brief 36 bytes: where the photon scattered, the direction it was travelling, its power (W).
/// `pos` is relative to the photon origin of its media (photonOrigin()): floats near the origin
/// keep sub-micrometre precision for a scene placed 1e5 units out (absolute floats there are
/// 7.8 mm apart, which made a small cloud 19% too dark).
struct Photon {
    float pos[3];  ///< relative to photonOrigin()
    float dir[3];
    float power[3];

    /// Position relative to the photon origin.
    Vec3 position() const { return {pos[0], pos[1], pos[2]}; }
    Vec3 direction() const { return {dir[0], dir[1], dir[2]}; }
    RGB flux() const { return {power[0], power[1], power[2]}; }
};

/// The point stored photon positions are relative to: the centre of the media bounds (the
/// origin when there are none).
inline Vec3 photonOrigin(const Box3 &mediaBounds) {
    return mediaBounds.empty() ? Vec3(0, 0, 0) : mediaBounds.center();
}

}  // namespace vdbp
