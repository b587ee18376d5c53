// vdb_photon — the render loop: pixels in parallel tiles, samples per pixel, into an Image.
#pragma once

#include "film/camera.h"
#include "film/image.h"
#include "integrators/integrator.h"

#include <functional>

namespace vdbp {

struct RenderLoopStats {
    double seconds = 0;
    uint64_t cameraSamples = 0;
    WorkCounts work;  ///< summed over the threads
};

/// Renders the whole frame. Pixel (x, y) sample s uses the random stream (seed, pixel, s), so
/// the image is the same whatever the thread count. With `aovs`, the image's aovs hold
/// direct/indirect/emission/background/transmittance ("*.R/G/B") and depth.Z, where background is
/// the radiance behind the media: beauty = direct + indirect + emission + background·transmittance.
Image renderImage(const Camera &camera, const Integrator &integrator, const RenderSettings &st,
                  bool aovs, RenderLoopStats &stats,
                  const std::function<void(uint64_t, uint64_t)> &progress);

}  // namespace vdbp
