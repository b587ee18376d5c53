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
                            double storeQ, uint64_t *countOnly) const {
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
            // Store all but the first scattering of a light's photon (pass 2 does direct light).
            if (!direct || storeFirst) {
                const uint64_t key = ditherKey(index, bounce, 0);
                if (!out) ++*countOnly;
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
            if (out) {  // (the pilot counts volume stores only)
                if (specularOnly) surface.caustic.push_back(makePhoton(hit.p, ray.dir, beta, ditherKey(index, bounce, 1)));
                else if (!direct || storeFirst) surface.global.push_back(makePhoton(hit.p, ray.dir, beta, ditherKey(index, bounce, 2)));
            }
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

std::vector<Photon> PhotonTracer::trace(uint64_t count, uint64_t seed, PhotonPassStats &stats,
                                        const std::function<void(uint64_t, uint64_t)> &progress,
                                        SurfacePhotonLists *surface) const {
    const auto start = std::chrono::steady_clock::now();
    stats = PhotonPassStats{};
    std::vector<Photon> all;
    if (surface) *surface = SurfacePhotonLists{};
    if (count == 0 || sourceCdf_.empty() || !(totalWeight_ > 0) || (media_.empty() && !surfaces_))
        return all;

    // Thinning of the volume map's stores: q given, or "auto" from a pilot.
    double pilotPerPhoton = 0;
    const double storeQ = storeProbability_ > 0 ? std::min(1.0, storeProbability_)
                                                : autoStoreProbability(count, seed, pilotPerPhoton);
    stats.storeProbability = storeQ;
    stats.storeProbabilityAuto = !(storeProbability_ > 0);
    if (cancelled()) return all;
    const uint64_t available = availableMemoryBytes();
    const uint64_t maxStored = available / kBytesPerStoredPhoton;
    if (double(count) * pilotPerPhoton * storeQ > kPilotRefusalFactor * double(maxStored))
        throw Error(kExitOutOfMemory,
                    pilotOutOfMemoryMessage(pilotPerPhoton, storeQ, count, available));

    // Step 1: per-block buffers, no locks.
    constexpr uint64_t kBlock = 4096;
    const uint64_t blocks = (count + kBlock - 1) / kBlock;
    std::vector<std::vector<Photon>> perBlock(blocks);
    std::vector<SurfacePhotonLists> perBlockSurface(surfaces_ ? blocks : 0);
    std::atomic<uint64_t> done{0}, stored{0}, traced{0};
    std::atomic<bool> overBudget{false};
    tbb::parallel_for(tbb::blocked_range<uint64_t>(0, blocks, 1), [&](const tbb::blocked_range<uint64_t> &r) {
        Media::Accessor acc = media_.accessor();
        std::unique_ptr<EmissionSequence> sequence(sobol_ ? new EmissionSequence(seed) : nullptr);
        for (uint64_t b = r.begin(); b != r.end(); ++b) {
            const uint64_t i0 = b * kBlock, i1 = std::min(count, i0 + kBlock);
            std::vector<Photon> &out = perBlock[b];
            SurfacePhotonLists scratch;
            SurfacePhotonLists &sout = surfaces_ ? perBlockSurface[b] : scratch;
            for (uint64_t i = i0; i < i1; ++i) {
                if (cancelled() || overBudget.load(std::memory_order_relaxed)) return;
                const size_t before = out.size() + sout.caustic.size() + sout.global.size();
                traceOne(i, count, seed, sequence.get(), acc, &out, sout, storeQ);
                traced.fetch_add(1, std::memory_order_relaxed);
                const size_t added = out.size() + sout.caustic.size() + sout.global.size() - before;
                if (stored.fetch_add(added) + added > maxStored) overBudget.store(true);
            }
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
    stats.stored = all.size() + (surface ? surface->caustic.size() + surface->global.size() : 0);
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return all;
}

double PhotonTracer::autoStoreProbability(uint64_t count, uint64_t seed, double &perPhotonOut) const {
    perPhotonOut = 0;
    // The first photons of the pass itself (the same streams), traced without storing; the sum
    // of integer counts does not depend on how the threads split them.
    // In chunks of 64 photons, stopping after the chunk that reaches kPilotCollisions (walks of
    // max_bounces in a very dense medium): the same chunks whatever the threads.
    const uint64_t pilot = pilotPhotons(count);
    if (pilot == 0) return 1.0;
    constexpr uint64_t kChunk = 64;
    std::atomic<uint64_t> events{0};
    uint64_t traced = 0;
    while (traced < pilot && events.load() < kPilotCollisions && !cancelled()) {
        const uint64_t end = std::min(pilot, traced + kChunk);
        tbb::parallel_for(tbb::blocked_range<uint64_t>(traced, end, 8), [&](const tbb::blocked_range<uint64_t> &r) {
            Media::Accessor acc = media_.accessor();
            std::unique_ptr<EmissionSequence> sequence(sobol_ ? new EmissionSequence(seed) : nullptr);
            SurfacePhotonLists scratch;
            uint64_t n = 0;
            for (uint64_t i = r.begin(); i != r.end(); ++i) {
                if (cancelled()) break;
                traceOne(i, count, seed, sequence.get(), acc, nullptr, scratch, 1.0, &n);
            }
            events.fetch_add(n, std::memory_order_relaxed);
        });
        traced = end;
    }
    if (traced == 0) return 1.0;  // cancelled before the first chunk
    const double perPhoton = double(events.load()) / double(traced);
    perPhotonOut = perPhoton;
    return perPhoton > kAutoStoresPerPhoton ? kAutoStoresPerPhoton / perPhoton : 1.0;
}

std::string PhotonTracer::pilotOutOfMemoryMessage(double perPhoton, double q, uint64_t count,
                                                  uint64_t available) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.1f volume photons stored per photon (%.1f collisions, kept with "
                  "probability %.3g)", perPhoton * q, perPhoton, q);
    const uint64_t expected = uint64_t(double(count) * perPhoton * q);
    return std::string("photon pass: the pilot photons found ") + buf + ", so " +
           std::to_string(count) + " photons would store about " + std::to_string(expected) + " and need " +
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
