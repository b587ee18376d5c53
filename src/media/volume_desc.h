// vdb_photon — a volume (and its emission) as the scene file describes it.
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

struct EmissionDesc {
    enum class Mode { None, Color, Blackbody };
    Mode mode = Mode::None;
    std::string grid;            ///< grid name in the volume's file
    RGB color{1.0};              ///< Mode::Color
    double scale = 1.0;
    double temperatureScale = 1000.0;  ///< Mode::Blackbody: T = offset + scale * grid (kelvin)
    double temperatureOffset = 0.0;
    /// Blackbody: "normalized" (colour only, luminance 1 × scale) or "physical" (Planck radiance).
    bool physicalIntensity = false;
    double cutoffK = 500.0;      ///< blackbody: no emission below this temperature
    /// Optional grid whose value replaces σ_a as the emitter's density: source = mask·Le
    /// (fire glows where there is no smoke). Empty = source σ_a·Le.
    std::string densityMask;
};

struct VolumeDesc {
    std::string file;            ///< resolved path with the frame substituted
    std::string fileKey;         ///< as written in the scene (for messages)
    std::string densityGrid = "density";
    double densityScale = 1.0;
    RGB sigmaA{0.1};             ///< absorption per unit density per world unit
    RGB sigmaS{1.0};             ///< scattering per unit density per world unit
    double phaseG = 0.0;
    EmissionDesc emission;
    std::optional<std::array<double, 16>> transform;  ///< row-major, column vectors
    std::string keyPath;         ///< "volumes[0]" for messages
};

}  // namespace vdbp
