#include "integrators/renderer.h"

#include "core/cancel.h"

#include <tbb/parallel_for.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <stdexcept>
#include <chrono>
#include <mutex>

namespace vdbp {

namespace {
constexpr int kTile = 16;

/// Replace anything non-finite by 0: output never carries NaN or Inf.
float finite(double v) {
    const float f = float(v);
    return std::isfinite(f) ? f : 0.0f;
}

void addLayer(Image &img, const std::string &name, size_t pixel, const RGB &c) {
    img.aovs[name + ".R"][pixel] = finite(c.r);
    img.aovs[name + ".G"][pixel] = finite(c.g);
    img.aovs[name + ".B"][pixel] = finite(c.b);
}
}  // namespace

Image renderImage(const Camera &camera, const Integrator &integrator, const RenderSettings &st,
                  bool aovs, RenderLoopStats &stats,
                  const std::function<void(uint64_t, uint64_t)> &progress,
                  const PixelWindow *window) {
    const auto start = std::chrono::steady_clock::now();
    const int W = camera.width(), H = camera.height();
    const PixelWindow win = window ? *window : PixelWindow{0, 0, W, H};
    if (win.x0 < 0 || win.y0 < 0 || win.x1 > W || win.y1 > H || win.width() < 1 || win.height() < 1)
        throw std::invalid_argument("renderImage: window outside the frame");
    // The image holds the window; pixel streams are keyed by the place in the whole frame.
    const int IW = win.width(), IH = win.height();
    Image img(IW, IH);
    if (window) {
        img.originX = win.x0;
        img.originY = win.y0;
        img.displayWidth = W;
        img.displayHeight = H;
    }
    if (aovs) {
        for (const char *layer : {"direct", "indirect", "emission", "background", "transmittance"})
            for (const char *ch : {".R", ".G", ".B"})
                img.aovs[std::string(layer) + ch].assign(size_t(IW) * IH, 0.0f);
        img.aovs["depth.Z"].assign(size_t(IW) * IH, 0.0f);
    }
    const uint64_t totalPixels = uint64_t(IW) * IH;
    std::atomic<uint64_t> done{0};
    const int spp = std::max(1, st.spp);
    std::mutex workMutex;
    stats = RenderLoopStats{};
    stats.threads = int(std::min<size_t>(size_t(tbb::this_task_arena::max_concurrency()),
                                         tbb::global_control::active_value(
                                             tbb::global_control::max_allowed_parallelism)));

    // Tiles in scanline order, each thread taking the next one: the threads work side by side,
    // so their rays read nearby parts of the grids (TBB's recursive split of the image gave each
    // thread its own half). On one 2-core machine it measured 3-14% more CPU time for the same work at 2
    // threads on a machine whose two vCPUs share a core; whether this order helps there is not
    // measured (another showed no such growth either way). The image does not
    // depend on the order: each pixel's streams are keyed by its place in the frame.
    const int tilesX = (IW + kTile - 1) / kTile, tilesY = (IH + kTile - 1) / kTile;
    const int tileCount = tilesX * tilesY;
    std::atomic<int> nextTile{0};
    const auto renderTile = [&](int t) {
        const int ty = t / tilesX, tx = t % tilesX;
        const int y0 = win.y0 + ty * kTile, y1 = std::min(win.y1, y0 + kTile);
        const int x0 = win.x0 + tx * kTile, x1 = std::min(win.x1, x0 + kTile);
        const auto tileStart = std::chrono::steady_clock::now();
        ThreadState ts = integrator.makeThreadState();
        for (int y = y0; y != y1; ++y) {
            for (int x = x0; x != x1; ++x) {
                const size_t pixel = size_t(y) * W + x;  // the stream key: place in the frame
                const size_t local = size_t(y - win.y0) * IW + (x - win.x0);
                RadianceSample sum;
                double alpha = 0, depth = kInfinity;
                sum.L = sum.direct = sum.indirect = sum.emission = sum.background = RGB(0.0);
                sum.transmittance = RGB(0.0);
                for (int s = 0; s < spp; ++s) {
                    Rng rng(st.seed, pixel, uint64_t(s));
                    const double jx = rng.uniform(), jy = rng.uniform();
                    const RadianceSample rs = integrator.Li(camera.generateRay(x + jx, y + jy), rng, ts);
                    sum.L += rs.L;
                    sum.direct += rs.direct;
                    sum.indirect += rs.indirect;
                    sum.emission += rs.emission;
                    sum.background += rs.background;
                    sum.transmittance += rs.transmittance;
                    alpha += rs.alpha;
                    depth = std::min(depth, rs.depth);
                }
                const double inv = 1.0 / spp;
                float *px = img.pixel(x - win.x0, y - win.y0);
                px[0] = finite(sum.L.r * inv);
                px[1] = finite(sum.L.g * inv);
                px[2] = finite(sum.L.b * inv);
                px[3] = finite(std::clamp(alpha * inv, 0.0, 1.0));
                if (aovs) {
                    addLayer(img, "direct", local, sum.direct * inv);
                    addLayer(img, "indirect", local, sum.indirect * inv);
                    addLayer(img, "emission", local, sum.emission * inv);
                    // background holds the radiance behind the media, so that per pixel
                    // beauty = direct + indirect + emission + background·transmittance.
                    RGB bg(0.0);
                    for (int c = 0; c < 3; ++c)
                        if (sum.transmittance[c] > 0) bg[c] = sum.background[c] / sum.transmittance[c];
                    addLayer(img, "background", local, bg);
                    addLayer(img, "transmittance", local, sum.transmittance * inv);
                    img.aovs["depth.Z"][local] = std::isfinite(depth) ? float(depth) : 0.0f;
                }
            }
        }
        {
            const std::lock_guard<std::mutex> lock(workMutex);
            stats.work += ts.acc.counts;
            stats.busySeconds +=
                std::chrono::duration<double>(std::chrono::steady_clock::now() - tileStart).count();
            ++stats.tiles;
        }
        const uint64_t n = uint64_t(y1 - y0) * uint64_t(x1 - x0);
        const uint64_t d = done.fetch_add(n) + n;
        if (progress) progress(d, totalPixels);
    };
    tbb::parallel_for(0, std::max(1, std::min(stats.threads, tileCount)), [&](int) {
        for (int t; !cancelled() && (t = nextTile.fetch_add(1)) < tileCount;) renderTile(t);
    });
    stats.cameraSamples = totalPixels * uint64_t(spp);
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return img;
}

}  // namespace vdbp
