// vdb_photon — an RGBA float image plus optional named AOV layers, ready to be written.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace vdbp {

/// @brief Pixels row-major from the top-left; `rgba` holds 4 floats per pixel.
///
/// A crop or tile of a larger frame (docs/farm.md) says where it lies: its top-left pixel is
/// pixel (originX, originY) of a displayWidth × displayHeight frame (0 = the image itself). The
/// EXR writer makes that the data window and the frame the display window.
struct Image {
    int width = 0, height = 0;
    int originX = 0, originY = 0;
    int displayWidth = 0, displayHeight = 0;
    std::vector<float> rgba;
    /// Extra layers: channel name (e.g. "direct.R") -> width*height floats.
    std::map<std::string, std::vector<float>> aovs;

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0.0f) {}
    float *pixel(int x, int y) { return &rgba[(size_t(y) * width + x) * 4]; }
    const float *pixel(int x, int y) const { return &rgba[(size_t(y) * width + x) * 4]; }
};

/// String attributes written into the EXR header (scene, seed, settings, versions...).
using ImageMetadata = std::map<std::string, std::string>;

}  // namespace vdbp
