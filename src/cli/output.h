// vdb_photon — what `render` writes: colour management, the EXR (layers, header) and the preview.
//
// prepareOutput() runs before any long work, so a bad colour space, display or output folder
// fails at once; writeOutputs() runs after rendering.
#pragma once

#include "cli/options.h"
#include "color/color_manager.h"
#include "io/exr_writer.h"
#include "scene/scene_desc.h"

#include <string>

namespace vdbp {

struct OutputSetup {
    ColorManager color;
    std::string renderingSpace, outputSpace, display, view;
    ExrCompression compression = ExrCompression::Zip;
};

/// @brief The facts of a finished render that go into the EXR header.
struct RenderRecord {
    uint64_t photonsEmitted = 0, photonsStored = 0;
    double loadSeconds = 0, photonSeconds = 0, indexSeconds = 0, renderSeconds = 0;
    ImageMetadata extra;  ///< more header attributes (hashes, tile window: docs/farm.md)
};

/// Loads the OpenColorIO config, resolves the rendering space (--rendering-space, else the
/// scene's color.rendering_space), the output space, display and view, the compression, and
/// checks that the output folders are writable.
/// @throw vdbp::Error naming the flag, key or path.
OutputSetup prepareOutput(const RenderOptions &o, const SceneDesc &desc);

/// Converts the image to the output space and writes the EXR (and the preview) atomically.
void writeOutputs(const RenderOptions &o, const SceneDesc &desc, const OutputSetup &out,
                  Image &img, const RenderRecord &rec);

}  // namespace vdbp
