// vdb_photon — a stored volume photon.
#pragma once

#include "core/math.h"

namespace vdbp {

/// @brief 36 bytes: where the photon scattered, the direction it was travelling, its power (W).
struct Photon {
    float pos[3];
    float dir[3];
    float power[3];

    Vec3 position() const { return {pos[0], pos[1], pos[2]}; }
    Vec3 direction() const { return {dir[0], dir[1], dir[2]}; }
    RGB flux() const { return {power[0], power[1], power[2]}; }
};

}  // namespace vdbp
