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
    int threads = 1;          ///< worker threads the loop could use (TBB's arena concurrency)
    uint64_t tiles = 0;       ///< pieces of the frame the threads took (one ThreadState each)
    double busySeconds = 0;   ///< wall time summed over the pieces: busy / (seconds · threads) is
                              ///< how much of the threads' time went on pixels (the rest: idle at
                              ///< the end of the frame, start-up, or time taken by other processes)
};

/// @brief Part of the frame: pixels x0 <= x < x1, y0 <= y < y1 (top-left origin).
struct PixelWindow {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    int width() const { return x1 - x0; }
    int height() const { return y1 - y0; }
};

/// Renders the whole frame, or only `window` (a crop or tile: the image then holds the
/// window's pixels, with originX/Y and displayWidth/Height set). Pixel (x, y) sample s uses the random stream (seed, y·W + x, s) of its place in the
/// whole frame, so the image is the same whatever the thread count, and a tile's pixels are
/// bit for bit those of the full render. With `aovs`, the image's aovs hold
/// direct/indirect/emission/background/transmittance ("*.R/G/B") and depth.Z, where background is
/// the radiance behind the media: beauty = direct + indirect + emission + background·transmittance.
Image renderImage(const Camera &camera, const Integrator &integrator, const RenderSettings &st,
                  bool aovs, RenderLoopStats &stats,
                  const std::function<void(uint64_t, uint64_t)> &progress,
                  const PixelWindow *window = nullptr);

}  // namespace vdbp
