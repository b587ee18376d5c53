// vdb_photon — reading an OpenEXR image back (the renders `vdb_photon compare --scene` measures).
#pragma once

#include <string>

#include "film/image.h"

namespace vdbp {

/// @brief Reads the R, G, B and A channels of the first part of @p path as 32-bit floats
/// (half channels are converted; a missing channel reads 0, a missing A reads 1). Pixel (0,0)
/// is the top-left of the data window. AOV layers are not read.
/// @throw vdbp::Error(kExitBadInput, "<path>: ...") when the file cannot be read as OpenEXR.
Image readExrRgba(const std::string &path);

}  // namespace vdbp
