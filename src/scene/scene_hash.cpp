#include "scene/scene_hash.h"

#include "core/error.h"

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

namespace vdbp {

namespace {

/// Writes values exactly (doubles round-trip with 17 significant digits).
class Dump {
public:
    Dump &key(const char *k) { os_ << ';' << k << '='; return *this; }
    Dump &operator<<(double v) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.17g", v);
        os_ << buf;
        return *this;
    }
    Dump &operator<<(long long v) { os_ << v; return *this; }
    Dump &operator<<(const std::string &s) { os_ << s.size() << ':' << s; return *this; }
    Dump &operator<<(const Vec3 &v) { return *this << v.x() << ',' << v.y() << ',' << v.z(); }
    Dump &operator<<(const RGB &c) { return *this << c.r << ',' << c.g << ',' << c.b; }
    Dump &operator<<(char c) { os_ << c; return *this; }
    std::string str() const { return os_.str(); }

private:
    std::ostringstream os_;
};

void dumpVolume(Dump &d, const VolumeDesc &v) {
    d.key("file") << fileContentHash(v.file);
    d.key("density_grid") << v.densityGrid;
    d.key("density_scale") << v.densityScale;
    d.key("sigma_a") << v.sigmaA;
    d.key("sigma_s") << v.sigmaS;
    d.key("phase_g") << v.phaseG;
    const EmissionDesc &e = v.emission;
    d.key("emission") << (long long)e.mode << ',' << e.grid << ',' << e.color << ',' << e.scale << ','
                      << e.temperatureScale << ',' << e.temperatureOffset << ','
                      << (long long)e.physicalIntensity << ',' << e.cutoffK << ',' << e.densityMask;
    d.key("transform");
    if (v.transform)
        for (double a : *v.transform) d << a << ',';
}

void dumpSurface(Dump &d, const SurfaceDesc &s) {
    d.key("surface") << (long long)s.type << ',' << s.center << ',' << s.radius << ',' << s.corner
                     << ',' << s.edgeU << ',' << s.edgeV << ',' << s.point << ',' << s.normal;
    if (s.type == SurfaceDesc::Type::Mesh) d.key("mesh") << fileContentHash(s.file);
    d.key("transform");
    if (s.transform)
        for (double a : *s.transform) d << a << ',';
    const MaterialDesc &m = s.material;
    d.key("material") << (long long)m.type << ',' << m.albedo << ',' << m.ior;
}

void dumpLight(Dump &d, const LightDesc &l) {
    d.key("light") << (long long)l.type << ',' << l.direction << ',' << l.position << ','
                   << l.irradiance << ',' << l.intensity << ',' << l.coneAngleDeg << ','
                   << l.falloffAngleDeg << ',' << l.corner << ',' << l.edgeU << ',' << l.edgeV << ','
                   << l.radiance << ',' << (long long)l.visible;
}

std::string hashed(const std::string &text) { return "v1:" + fnv1a64Hex(text); }

}  // namespace

std::string fnv1a64Hex(const std::string &text) {
    uint64_t h = 0xcbf29ce484222325ULL;
    for (unsigned char c : text) {
        h ^= c;
        h *= 0x100000001b3ULL;
    }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", (unsigned long long)h);
    return hex;
}

std::string fileContentHash(const std::string &path) {
    // A frame's files are hashed once per process (render, then the EXR metadata).
    static std::mutex mutex;
    static std::map<std::string, std::string> cache;
    {
        std::lock_guard<std::mutex> lock(mutex);
        if (auto it = cache.find(path); it != cache.end()) return it->second;
    }
    std::ifstream f(path, std::ios::binary);
    if (!f) throw inputError(path, "cannot read the file to hash it");
    uLong crc = crc32(0L, Z_NULL, 0);
    std::vector<char> buf(size_t(1) << 20);
    unsigned long long size = 0;
    while (f) {
        f.read(buf.data(), std::streamsize(buf.size()));
        const std::streamsize n = f.gcount();
        if (n <= 0) break;
        crc = crc32(crc, reinterpret_cast<const Bytef *>(buf.data()), uInt(n));
        size += uint64_t(n);
    }
    if (f.bad()) throw inputError(path, "read error while hashing the file");
    char out[64];
    std::snprintf(out, sizeof out, "crc32:%08lx:%llu", (unsigned long)crc, size);
    std::lock_guard<std::mutex> lock(mutex);
    return cache[path] = out;
}

namespace {
/// A bool-or-"auto" setting for a hash: 0, 1, or −1 for "auto" (its own value: what it resolves
/// to depends only on the scene, which is hashed as well).
long long autoBool(const std::optional<bool> &b) { return b ? (long long)*b : -1LL; }
}  // namespace

std::string photonSceneHash(const SceneDesc &desc, const std::string &extra) {
    Dump d;
    // 2: render.photons counts the photons stored and lights aim at the bounds (a map made
    // before, for the same settings, holds other photons: it is refused and made again).
    d.key("photon_scene") << std::string("2");
    for (const VolumeDesc &v : desc.volumes) dumpVolume(d, v);
    for (const LightDesc &l : desc.lights) dumpLight(d, l);
    // The photons follow mirrors and glass: a glass sphere focuses them into the medium. (Only
    // with surfaces, so that the maps of scenes without any keep their hashes.)
    for (const SurfaceDesc &s : desc.surfaces) dumpSurface(d, s);
    const RenderSettings &r = desc.render;
    d.key("photons") << r.photons;
    d.key("seed") << (long long)r.seed;
    d.key("max_bounces") << (long long)r.maxBounces;
    // The resolved choice (what the map holds), so that "auto" and the explicit value it
    // resolves to share their maps.
    const bool otherLight = std::any_of(desc.lights.begin(), desc.lights.end(), [](const LightDesc &l) {
        return l.type != LightDesc::Type::Environment;
    });
    d.key("environment_by_photons") << (long long)r.environmentByPhotonsOn(otherLight);
    // What decides whether first scatterings are stored ("auto" resolves from the volumes above).
    d.key("first_scatterings") << autoBool(r.finalGather) << ','
                               << (long long)r.finalGatherDirectByPhotons;
    // Thinning: −1 for "auto" (resolved from the scene and the photon settings above).
    d.key("store_probability") << r.photonStoreProbability.value_or(-1.0);
    d.key("photon_sampler") << std::string(r.photonSobol ? "sobol" : "independent");
    d.key("extra") << extra;
    return hashed(d.str());
}

std::string imageHash(const SceneDesc &desc, const std::string &photonHash, const std::string &extra) {
    Dump d;
    d.key("image") << photonHash;
    const CameraDesc &c = desc.camera;
    d.key("camera") << c.position << ',' << c.lookAt << ',' << c.up << ',' << c.fovDeg << ','
                    << (long long)c.width << ',' << (long long)c.height;
    const RenderSettings &r = desc.render;
    d.key("integrator") << std::string(integratorName(r.integrator));
    d.key("settings") << (long long)r.gatherK << ',' << r.maxGatherRadius << ','
                      << (long long)r.densityNormalizedGather << ',' << (long long)r.gatherPhaseOrder << ','
                      << (long long)r.shadowRays << ',' << (long long)r.spp << ',' << r.step << ','
                      << r.adaptiveThreshold << ',' << (long long)r.maxSubdivisions << ','
                      << r.minTransmittance;
    // Only when it takes effect, so that images rendered without it keep the hashes they had
    // before it.
    if (r.shadowCacheInEffect())
        d.key("shadow_cache") << r.shadowCacheSpacing;
    d.key("gather_mode") << autoBool(r.finalGather) << ',' << autoBool(r.radianceCache) << ','
                         << r.radianceCacheSpacing << ',' << (long long)r.finalGatherDirectByPhotons;
    // Only when set, so that "auto" images keep the hashes they had before the key existed.
    if (r.finalGatherBounces) d.key("final_gather_bounces") << (long long)*r.finalGatherBounces;
    // The photon-scene hash has whether the map holds the sky; "shadow_rays" and "final_gather"
    // share that map but not the image (only when set, as above).
    if (r.environmentDirect != RenderSettings::EnvironmentDirect::Auto)
        d.key("environment_direct") << (long long)r.environmentDirect;
    // The surface photon maps' estimates (only with surfaces, where they take effect).
    if (!desc.surfaces.empty())
        d.key("surface_gather") << (long long)r.causticGatherK << ',' << (long long)r.surfaceGatherK;
    d.key("aovs");
    for (const std::string &a : r.aovs) d << a << ',';
    d.key("extra") << extra;
    return hashed(d.str());
}

}  // namespace vdbp
