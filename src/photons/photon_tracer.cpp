#include "photons/photon_tracer.h"

#include "core/cancel.h"
#include "core/error.h"
#include "core/memory.h"
#include "media/free_flight.h"
#include "surfaces/surface_scene.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>

namespace vdbp {

PhotonTracer::PhotonTracer(const Media &media, const std::vector<const Light *> &lights,
                           const VolumeEmitter *emitter, int maxBounces,
                           std::vector<bool> storeFirstScatter)
    : media_(media), lights_(lights), emitter_(emitter && !emitter->empty() ? emitter : nullptr),
      maxBounces_(maxBounces), storeFirst_(std::move(storeFirstScatter)),
      origin_(photonOrigin(media.bounds())) {
    storeFirst_.resize(lights_.size(), false);
    for (const Light *l : lights_) {
        totalWeight_ += std::max(0.0, l->power().average());
        sourceCdf_.push_back(totalWeight_);
    }
    if (emitter_) {
        totalWeight_ += emitter_->power().average();
        sourceCdf_.push_back(totalWeight_);
    }
}

RGB PhotonTracer::totalPower() const {
    RGB p(0.0);
    for (const Light *l : lights_) p += l->power();
    if (emitter_) p += emitter_->power();
    return p;
}

bool PhotonTracer::hasWork() const {
    return !sourceCdf_.empty() && totalWeight_ > 0 && !(media_.empty() && !surfaces_);
}

namespace {
uint64_t ditherKey(uint64_t photon, int bounce, int map) {
    return photon * 0x9e3779b97f4a7c15ULL + uint64_t(bounce) * 4 + uint64_t(map);
}
/// The thinning coin of a volume store, uniform in [0, 1): a hash of (seed, photon, bounce),
/// independent of the power's dither (mix64 of the bare key) and of the photon's stream.
double storeCoin(uint64_t seed, uint64_t key) {
    return double(mix64(mix64(key ^ 0x5707'e0c0'1d5ULL) + seed * 0xbf58476d1ce4e5b9ULL) >> 11) * 0x1p-53;
}
}  // namespace

Photon PhotonTracer::makePhoton(const Vec3 &pos, const Vec3 &dir, const RGB &power, uint64_t key) const {
    Photon p;
    for (int c = 0; c < 3; ++c) p.pos[c] = float(pos[c] - origin_[c]);
    p.setDirection(dir);
    // The power's rounding dither from `key` (photon, bounce, map), not from the path's stream.
    p.setFlux(power, double(mix64(key) >> 11) * 0x1p-53);
    return p;
}

void PhotonTracer::traceOne(uint64_t index, uint64_t count, uint64_t seed, EmissionSequence *sequence,
                            Media::Accessor &acc, std::vector<Photon> *out, SurfacePhotonLists &surface,
                            double storeQ, PilotCounts *counts, ScatterCounts *scatters) const {
    Rng rng(seed, 0x9407'0000'0000ULL + index);
    // The source, then where on it and towards where: point `index` of the sequence, or draws.
    double u[EmissionSequence::kDims];
    if (sequence) sequence->point(index, u);
    else
        for (double &v : u) v = rng.uniform();
    EmissionSample es;
    std::copy(u + 1, u + EmissionSequence::kDims, es.u);
    // Choose a source in proportion to its power.
    const double x = u[0] * totalWeight_;
    size_t src = size_t(std::upper_bound(sourceCdf_.begin(), sourceCdf_.end(), x) - sourceCdf_.begin());
    src = std::min(src, sourceCdf_.size() - 1);
    const double pSrc = (sourceCdf_[src] - (src ? sourceCdf_[src - 1] : 0.0)) / totalWeight_;
    if (!(pSrc > 0)) return;
    const bool fromVolume = src >= lights_.size();
    const bool storeFirst = fromVolume || storeFirst_[src];
    const PhotonEmission em = fromVolume ? emitter_->emitPhoton(es, rng, acc) : lights_[src]->emitPhotonAt(es);
    RGB beta = em.power / (pSrc * double(count));
    if (!beta.isFinite() || beta.isBlack()) return;
    const double beta0 = beta.maxComponent();

    Ray ray = em.ray;
    if (pullBack_ > 0 && !fromVolume && lights_[src]->isDistant()) ray.org -= ray.dir * pullBack_;
    bool direct = true;         // no event yet: the photon still carries direct light
    bool specularOnly = false;  // every event so far was a specular surface (L S+)
    bool scattered = false;     // the photon scattered in the media before
    for (int bounce = 0; bounce < maxBounces_; ++bounce) {
        // Russian roulette once the power has become small next to what the photon left with.
        const double m = beta.maxComponent() / beta0;
        if (m < 0.1) {
            if (rng.uniform() >= m) return;
            beta /= m;
        }
        // Free flight to the next real collision (spectral tracking), or to the nearest surface.
        SurfaceHit hit;
        const bool toSurface = surfaces_ && surfaces_->intersect(ray, kInfinity, hit);
        RealCollision rc;
        rc.escaped = true;
        if (!media_.empty())
            rc = trackToCollision(media_, acc, ray, toSurface ? hit.t : kInfinity, rng, false, beta,
                                  [](double, const MediumPoint &, double) {});
        if (!beta.isFinite() || beta.isBlack()) return;
        if (rc.scattered) {
            if (scatters) ++(scattered ? scatters->later : scatters->first);
            scattered = true;
            // Store all but the first scattering of a light's photon (pass 2 does direct light).
            if (!direct || storeFirst) {
                const uint64_t key = ditherKey(index, bounce, 0);
                if (!out) ++counts->volume;
                else if (storeQ >= 1) out->push_back(makePhoton(rc.position, ray.dir, beta, key));
                else if (storeCoin(seed, key) < storeQ)
                    out->push_back(makePhoton(rc.position, ray.dir, beta / storeQ, key));
            }
            direct = specularOnly = false;
            const double u1 = rng.uniform(), u2 = rng.uniform();
            ray = {rc.position, rc.phase.sample(ray.dir, u1, u2)};
            continue;
        }
        if (!rc.escaped || !toSurface) return;  // absorbed, or left the scene

        // A surface: occluders absorb, diffuse surfaces store and reflect, specular ones turn.
        const Material &mat = *hit.material;
        SurfaceSample s;
        const double u1 = rng.uniform(), u2 = rng.uniform();
        if (mat.kind() == Material::Kind::Occluder) return;
        if (mat.kind() == Material::Kind::Diffuse) {
            if (!out)
                counts->surface += specularOnly || !direct || storeFirst;  // the pilot counts
            else if (specularOnly)
                surface.caustic.push_back(makePhoton(hit.p, ray.dir, beta, ditherKey(index, bounce, 1)));
            else if (!direct || storeFirst)
                surface.global.push_back(makePhoton(hit.p, ray.dir, beta, ditherKey(index, bounce, 2)));
            const double q = std::min(1.0, mat.albedo().maxComponent());
            if (!(q > 0) || rng.uniform() >= q) return;
            if (!mat.sample(ray.dir, hit.n, u1, u2, s)) return;
            beta *= s.weight / q;
            direct = specularOnly = false;
        } else {
            if (!mat.sample(ray.dir, hit.n, u1, u2, s)) return;
            beta *= s.weight;  // flux: no radiance scaling through a refraction
            specularOnly = direct || specularOnly;
            direct = false;
        }
        ray = spawnRay(hit, s.dir);
    }
}

double PhotonTracer::storeProbabilityFor(double volumePerPhoton) const {
    if (storeProbability_ > 0) return std::min(1.0, storeProbability_);
    return volumePerPhoton > kAutoStoresPerPhoton ? kAutoStoresPerPhoton / volumePerPhoton : 1.0;
}

double PhotonTracer::PilotCounts::relativeError() const {
    if (photons < 2 || volume + surface == 0) return kInfinity;
    const double n = double(photons), mean = double(volume + surface) / n;
    const double var = std::max(0.0, (sumSquares - n * mean * mean) / (n - 1));
    return std::sqrt(var / n) / mean;
}

PhotonTracer::PilotCounts PhotonTracer::pilot(uint64_t maxPhotons, uint64_t chunk, uint64_t stored,
                                              uint64_t seed) const {
    // The first photons of the pass itself (the same streams), traced without storing, in
    // chunks that every thread count splits alike; integer counts (and the squares of each
    // photon's, exact in a double below 2^53) summed, so the counts do not depend on the split,
    // and every decision to go on is taken between chunks.
    PilotCounts all;
    const uint64_t streamCount = std::max<uint64_t>(maxPhotons, 1);  // scales the power only
    chunk = std::max<uint64_t>(chunk, 1);
    while (all.photons < maxPhotons && !cancelled()) {
        if (all.volume >= kPilotCollisions) break;
        if (stored > 0 && all.photons > 0) {
            if (all.photons >= kPilotMinPhotons && all.relativeError() <= kPilotRelError) break;
            if (all.photons >= budgetCount(stored, all).emit) break;  // no more pilot than pass
        }
        const uint64_t begin = all.photons, end = std::min(maxPhotons, begin + chunk);
        std::atomic<uint64_t> volume{0}, surface{0}, squares{0};
        tbb::parallel_for(tbb::blocked_range<uint64_t>(begin, end, 8), [&](const auto &r) {
            Media::Accessor acc = media_.accessor();
            std::unique_ptr<EmissionSequence> sequence(sobol_ ? new EmissionSequence(seed)
                                                              : nullptr);
            SurfacePhotonLists scratch;
            uint64_t v = 0, f = 0, sq = 0;
            for (uint64_t i = r.begin(); i != r.end(); ++i) {
                if (cancelled()) break;
                PilotCounts one;
                traceOne(i, streamCount, seed, sequence.get(), acc, nullptr, scratch, 1.0, &one);
                v += one.volume;
                f += one.surface;
                sq += (one.volume + one.surface) * (one.volume + one.surface);
            }
            volume.fetch_add(v, std::memory_order_relaxed);
            surface.fetch_add(f, std::memory_order_relaxed);
            squares.fetch_add(sq, std::memory_order_relaxed);
        });
        if (cancelled()) break;
        all.photons = end;
        all.volume += volume;
        all.surface += surface;
        all.sumSquares += double(squares.load());
    }
    return all;
}

PhotonBudget PhotonTracer::budgetCount(uint64_t stored, const PilotCounts &c) const {
    PhotonBudget b;
    b.pilotPhotons = c.photons;
    b.volumePerPhoton = c.volumePerPhoton();
    b.surfacePerPhoton = c.surfacePerPhoton();
    b.storeProbability = storeProbabilityFor(b.volumePerPhoton);
    // At most kMaxEmittedPerStored a photon asked for, at least kMinEmitted (or what is asked).
    const double cap =
        std::max(1.0, std::floor(std::min(kMaxEmittedPerStored * double(stored), 4e18)));
    const double floor = double(std::min<uint64_t>(stored, kMinEmitted));
    const double m = b.storesPerPhoton();
    const double want = m > 0 ? std::round(double(stored) / m) : kInfinity;
    b.capped = !(want <= cap);
    b.floored = want < floor;
    b.emit = uint64_t(b.capped ? cap : b.floored ? floor : want);
    return b;
}

PhotonBudget PhotonTracer::budgetForStored(uint64_t stored, uint64_t seed) const {
    if (stored == 0 || !hasWork()) return PhotonBudget{};
    // The pilot: within the cap; its chunks no bigger than the pass would be in a medium where
    // every photon keeps kAutoStoresPerPhoton (a budget of a few photons in a dense medium).
    const uint64_t cap = budgetCount(stored, PilotCounts{}).emit;
    const uint64_t chunk =
        std::min<uint64_t>(kPilotChunk, uint64_t(std::ceil(double(stored) / kAutoStoresPerPhoton)));
    return budgetCount(stored, pilot(std::min(kPilotMaxPhotons, cap), chunk, stored, seed));
}

std::vector<Photon> PhotonTracer::traceStored(
    uint64_t stored, uint64_t seed, PhotonPassStats &stats,
    const std::function<void(uint64_t, uint64_t)> &progress, SurfacePhotonLists *surface) const {
    const auto start = std::chrono::steady_clock::now();
    const PhotonBudget b = budgetForStored(stored, seed);
    std::vector<Photon> out = traceEmitted(b, seed, stats, progress, surface);
    stats.target = stored;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

std::vector<Photon> PhotonTracer::trace(uint64_t count, uint64_t seed, PhotonPassStats &stats,
                                        const std::function<void(uint64_t, uint64_t)> &progress,
                                        SurfacePhotonLists *surface) const {
    const auto start = std::chrono::steady_clock::now();
    // Thinning of the volume map's stores: q given, or "auto" from a pilot.
    PilotCounts c;
    if (!(storeProbability_ > 0) && count > 0 && hasWork())
        c = pilot(pilotPhotons(count), kPilotChunk, 0, seed);
    PhotonBudget b;
    b.emit = count;
    b.pilotPhotons = c.photons;
    b.volumePerPhoton = c.volumePerPhoton();
    b.surfacePerPhoton = c.surfacePerPhoton();
    b.storeProbability = storeProbabilityFor(b.volumePerPhoton);
    std::vector<Photon> out = traceEmitted(b, seed, stats, progress, surface);
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

std::vector<Photon> PhotonTracer::traceEmitted(
    const PhotonBudget &b, uint64_t seed, PhotonPassStats &stats,
    const std::function<void(uint64_t, uint64_t)> &progress, SurfacePhotonLists *surface) const {
    stats = PhotonPassStats{};
    stats.storeProbability = b.storeProbability;
    stats.storeProbabilityAuto = !(storeProbability_ > 0);
    stats.pilotPhotons = b.pilotPhotons;
    stats.pilotStoresPerPhoton = b.storesPerPhoton();
    stats.emissionCapped = b.capped;
    stats.emissionFloored = b.floored;
    std::vector<Photon> all;
    if (surface) *surface = SurfacePhotonLists{};
    const uint64_t count = b.emit;
    const double storeQ = b.storeProbability;
    if (count == 0 || !hasWork() || cancelled()) return all;

    // A pass the pilot shows would far outgrow the memory left is refused before it starts.
    const uint64_t available = availableMemoryBytes();
    const uint64_t maxStored = available / kBytesPerStoredPhoton;
    if (double(count) * b.storesPerPhoton() > kPilotRefusalFactor * double(maxStored))
        throw Error(kExitOutOfMemory, pilotOutOfMemoryMessage(b, available));
    if (progress) progress(0, count);

    // Step 1: per-block buffers, no locks.
    constexpr uint64_t kBlock = 4096;
    const uint64_t blocks = (count + kBlock - 1) / kBlock;
    std::vector<std::vector<Photon>> perBlock(blocks);
    std::vector<SurfacePhotonLists> perBlockSurface(surfaces_ ? blocks : 0);
    std::atomic<uint64_t> done{0}, stored{0}, traced{0}, firstScatterings{0}, laterScatterings{0};
    std::atomic<bool> overBudget{false};
    tbb::parallel_for(tbb::blocked_range<uint64_t>(0, blocks, 1), [&](const tbb::blocked_range<uint64_t> &r) {
        Media::Accessor acc = media_.accessor();
        std::unique_ptr<EmissionSequence> sequence(sobol_ ? new EmissionSequence(seed) : nullptr);
        for (uint64_t b = r.begin(); b != r.end(); ++b) {
            const uint64_t i0 = b * kBlock, i1 = std::min(count, i0 + kBlock);
            std::vector<Photon> &out = perBlock[b];
            SurfacePhotonLists scratch;
            SurfacePhotonLists &sout = surfaces_ ? perBlockSurface[b] : scratch;
            ScatterCounts scatters;  // integers: their sum does not depend on the thread count
            for (uint64_t i = i0; i < i1; ++i) {
                if (cancelled() || overBudget.load(std::memory_order_relaxed)) return;
                const size_t before = out.size() + sout.caustic.size() + sout.global.size();
                traceOne(i, count, seed, sequence.get(), acc, &out, sout, storeQ, nullptr, &scatters);
                traced.fetch_add(1, std::memory_order_relaxed);
                const size_t added = out.size() + sout.caustic.size() + sout.global.size() - before;
                if (stored.fetch_add(added) + added > maxStored) overBudget.store(true);
            }
            firstScatterings.fetch_add(scatters.first, std::memory_order_relaxed);
            laterScatterings.fetch_add(scatters.later, std::memory_order_relaxed);
            out.shrink_to_fit();  // no growth slack left over while the next blocks run
            sout.caustic.shrink_to_fit();
            sout.global.shrink_to_fit();
            const uint64_t d = done.fetch_add(i1 - i0) + (i1 - i0);
            if (progress) progress(d, count);
        }
    });
    if (overBudget)
        throw Error(kExitOutOfMemory,
                    outOfMemoryMessage(stored, traced, count, available, maxBounces_));

    // Step 2: concatenate in block order, so the map does not depend on the thread count.
    size_t total = 0;
    for (const auto &v : perBlock) total += v.size();
    all.reserve(total);
    for (auto &v : perBlock) {
        all.insert(all.end(), v.begin(), v.end());
        std::vector<Photon>().swap(v);
    }
    if (surface)
        for (SurfacePhotonLists &v : perBlockSurface) {
            surface->caustic.insert(surface->caustic.end(), v.caustic.begin(), v.caustic.end());
            surface->global.insert(surface->global.end(), v.global.begin(), v.global.end());
            v = SurfacePhotonLists{};
        }
    stats.emitted = traced;
    stats.firstScatterings = firstScatterings;
    stats.laterScatterings = laterScatterings;
    stats.stored = all.size() + (surface ? surface->caustic.size() + surface->global.size() : 0);
    return all;
}

std::string PhotonTracer::pilotOutOfMemoryMessage(const PhotonBudget &b, uint64_t available) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "%.1f photons stored per photon (%.1f volume collisions kept with probability "
                  "%.3g, %.1f on surfaces)",
                  b.storesPerPhoton(), b.volumePerPhoton, b.storeProbability, b.surfacePerPhoton);
    const uint64_t expected = uint64_t(double(b.emit) * b.storesPerPhoton());
    return std::string("photon pass: the pilot photons found ") + buf + ", so " +
           std::to_string(b.emit) + " photons would store about " + std::to_string(expected) + " and need " +
           formatBytes(memoryForPhotons(expected)) + ", more than the " + formatBytes(available) +
           " left within " + memoryLimitText() + "; lower --photons, set render.photon_store_probability "
           "lower, or raise --max-memory";
}

std::string PhotonTracer::outOfMemoryMessage(uint64_t stored, uint64_t traced, uint64_t count,
                                             uint64_t available, int maxBounces) {
    std::string msg = "photon pass: " + std::to_string(stored) + " photons stored after " +
                      std::to_string(traced) + " of " + std::to_string(count) +
                      " traced would need " + formatBytes(memoryForPhotons(stored)) +
                      ", more than the " + formatBytes(available) + " left within " +
                      memoryLimitText();
    const double perPhoton = traced ? double(stored) / double(traced) : 0;
    if (perPhoton > 100)
        msg += " (each photon scatters ~" + std::to_string(uint64_t(perPhoton)) +
               " times: a dense, barely absorbing medium; render.max_bounces is " +
               std::to_string(maxBounces) + ")";
    return msg + "; lower --photons or raise --max-memory";
}

}  // namespace vdbp
