// vdb_photon — reading a JSON scene file into a SceneDesc (see scene_loader.h).
//
// Every key, its type, default, range and units is in docs/scene-format.md, the one table of
// them (a copy here went stale). Each key is read once below, by the section that owns it
// (camera, volumes[i] and their emission, color, lights[i], surfaces[i] and their material,
// render), through ParamDict, which checks type and range and turns any key nobody read into an
// error with a "did you mean".
#include "scene/scene_loader.h"

#include "core/error.h"
#include "scene/param_dict.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace vdbp {

using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------
// Reading and parsing the file
// ---------------------------------------------------------------------------------------------

std::string readTextFile(const std::string &path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw inputError(path, "is a directory, not a scene file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw inputError(path, std::string("cannot open scene file: ") + std::strerror(errno));
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw inputError(path, "cannot read scene file");
    return text.str();
}

/// nlohmann's explanation without its "[json.exception.parse_error.101] parse error at ...: ".
std::string jsonReason(const std::string &what) {
    std::string reason = what;
    const size_t bracket = reason.find("] ");
    if (reason.rfind("[json.exception.", 0) == 0 && bracket != std::string::npos)
        reason = reason.substr(bracket + 2);
    if (reason.rfind("parse error", 0) == 0) {
        const size_t colon = reason.find(": ");
        if (colon != std::string::npos) reason = reason.substr(colon + 2);
    }
    for (char &c : reason)
        if (c == '\n' || c == '\r') c = ' ';
    return reason;
}

/// "file:line:column" of a 1-based byte offset as nlohmann reports it (the last byte read).
std::string textLocation(const std::string &source, const std::string &text, size_t byte) {
    const size_t index = std::min(byte > 0 ? byte - 1 : 0, text.size());
    size_t line = 1, lineStart = 0;
    for (size_t i = 0; i < index; ++i)
        if (text[i] == '\n') { ++line; lineStart = i + 1; }
    return source + ":" + std::to_string(line) + ":" + std::to_string(index - lineStart + 1);
}

/// Parse JSON text (comments allowed); errors name the file, line and column.
json parseJsonText(const std::string &text, const std::string &source) {
    try {
        return json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
    } catch (const json::parse_error &e) {
        throw inputError(textLocation(source, text, e.byte),
                         "invalid JSON: " + jsonReason(e.what()));
    } catch (const json::exception &e) {
        throw inputError(source, "invalid JSON: " + jsonReason(e.what()));
    }
}

// ---------------------------------------------------------------------------------------------
// --set overrides
// ---------------------------------------------------------------------------------------------

bool isIndex(const std::string &s) {
    return !s.empty() && s.size() < 10 &&
           std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit((unsigned char)c); });
}

/// "volumes[0].phase_g" or "volumes.0.phase_g" -> {"volumes", "0", "phase_g"}.
std::vector<std::string> splitKeyPath(const std::string &keys, const std::string &where) {
    std::vector<std::string> out(1);
    for (size_t i = 0; i < keys.size(); ++i) {
        const char c = keys[i];
        if (c == '.' || c == '[') {
            out.emplace_back();
        } else if (c == ']') {
            if (i + 1 < keys.size() && keys[i + 1] != '.' && keys[i + 1] != '[')
                throw inputError(where, "expected '.' or '[' after ']' in the key path");
            if (i + 1 < keys.size() && keys[i + 1] == '.') {
                ++i;
                out.emplace_back();
            }
        } else {
            out.back() += c;
        }
    }
    for (const std::string &k : out)
        if (k.empty()) throw inputError(where, "empty key in the key path");
    return out;
}

/// The key path as messages write it: {"volumes", "0", "phase_g"} -> "volumes[0].phase_g".
std::string canonicalKeyPath(const std::vector<std::string> &keys) {
    std::string out;
    for (const std::string &k : keys)
        out = isIndex(k) ? out + "[" + k + "]" : joinKeyPath(out, k);
    return out;
}

/// One step down the override path; creates missing object keys, never array elements.
json &overrideStep(json &node, const std::string &key, const std::string &walked,
                   const std::string &where) {
    if (node.is_array()) {
        if (!isIndex(key))
            throw inputError(where, walked + " is an array; expected an index, got '" + key + "'");
        const size_t i = std::stoul(key);
        if (i >= node.size())
            throw inputError(where, "no " + walked + "[" + key + "] (" + walked + " has " +
                                        std::to_string(node.size()) + " element" +
                                        (node.size() == 1 ? "" : "s") + ")");
        return node[i];
    }
    if (node.is_null() && isIndex(key))
        throw inputError(where, "no " + walked + "[" + key + "] (" + walked + " is missing)");
    if (node.is_null()) node = json::object();
    if (!node.is_object())
        throw inputError(where, (walked.empty() ? "the scene" : walked) + " is " +
                                    describeJson(node) + ", not an object");
    return node[key];
}

/// The right-hand side of an override: JSON if it parses, else the text as a string.
json overrideValue(const std::string &text, const std::string &where) {
    try {
        return json::parse(text);
    } catch (const json::parse_error &) {
        return json(text);
    } catch (const json::exception &e) {
        throw inputError(where, jsonReason(e.what()));
    }
}

/// If an error names a key some override set, say so: "... (from --set render.spp=0)".
Error annotateOverride(const Error &e, const std::string &source,
                       const std::vector<std::string> &overrides) {
    const std::string msg = e.what();
    for (auto o = overrides.rbegin(); o != overrides.rend(); ++o) {
        const size_t eq = o->find('=');
        const std::string prefix =
            source + ": " + canonicalKeyPath(splitKeyPath(o->substr(0, eq), "--set " + *o));
        if (msg.rfind(prefix, 0) == 0 && msg.size() > prefix.size() &&
            std::strchr(":[.", msg[prefix.size()]))
            return Error(e.code(), msg + " (from --set " + *o + ")");
    }
    return e;
}

// ---------------------------------------------------------------------------------------------
// Frames and paths
// ---------------------------------------------------------------------------------------------

std::string formatFrame(int frame, int width, bool zeroPad) {
    char buf[64];
    std::snprintf(buf, sizeof buf, zeroPad ? "%0*d" : "%*d", width, frame);
    return buf;
}

/// Length of a printf frame spec at `i` ("%d", "%04d", "%4d"), 0 if there is none.
size_t printfSpecLength(const std::string &p, size_t i, int &width, bool &zeroPad) {
    size_t j = i + 1;
    zeroPad = j < p.size() && p[j] == '0';
    if (zeroPad) ++j;
    const size_t digits = j;
    while (j < p.size() && std::isdigit((unsigned char)p[j]) && j - digits < 2) ++j;
    if (j >= p.size() || p[j] != 'd') return 0;
    width = j > digits ? std::stoi(p.substr(digits, j - digits)) : 0;
    return j + 1 - i;
}

std::string resolvePath(const std::string &file, const std::string &dir) {
    const std::filesystem::path p(file);
    if (p.is_absolute() || dir.empty()) return file;
    return (std::filesystem::path(dir) / p).lexically_normal().string();
}

// ---------------------------------------------------------------------------------------------
// Scene sections
// ---------------------------------------------------------------------------------------------

std::string withArticle(const std::string &word) {
    return (std::strchr("aeiou", word.empty() ? 'x' : word[0]) ? "an " : "a ") + word;
}

CameraDesc parseCamera(ParamDict d) {
    d.describeAs("the camera");
    CameraDesc c;
    c.position = d.getVec3("position", c.position);
    c.lookAt = d.getVec3("look_at", c.lookAt);
    c.up = d.getDirection("up", c.up);
    c.fovDeg = d.getDouble("fov", c.fovDeg, ParamRange::open(0, 180));
    const std::vector<int> res =
        d.getInts("resolution", {c.width, c.height}, 2, ParamRange::closed(1, 65536));
    c.width = res[0];
    c.height = res[1];

    // The view direction must exist and must not be along `up`.
    const Vec3 view = c.lookAt - c.position;
    if (!(view.length() > 0)) throw d.error("look_at", "must differ from " + d.keyPath("position"));
    if (!(view.cross(c.up).length() > 1e-9 * view.length()))
        throw d.error("up", "must not be parallel to the view direction (look_at - position)");
    return c;
}

EmissionDesc parseEmission(ParamDict d) {
    EmissionDesc e;
    const std::string mode = d.requireEnum("mode", {"color", "blackbody"});
    d.describeAs(withArticle(mode) + " emission");
    e.grid = d.requireString("grid");
    if (e.grid.empty()) throw d.error("grid", "must name a grid");
    e.scale = d.getDouble("scale", e.scale, ParamRange::atLeast(0));
    if (mode == "color") {
        e.mode = EmissionDesc::Mode::Color;
        e.color = d.getRGB("color", e.color, ParamRange::atLeast(0));
    } else {
        e.mode = EmissionDesc::Mode::Blackbody;
        e.temperatureScale =
            d.getDouble("temperature_scale", e.temperatureScale, ParamRange::atLeast(0));
        e.temperatureOffset = d.getDouble("temperature_offset", e.temperatureOffset);
        e.physicalIntensity =
            d.getEnum("intensity", "normalized", {"normalized", "physical"}) == "physical";
        e.cutoffK = d.getDouble("cutoff", e.cutoffK, ParamRange::open(0, 40000));
    }
    e.densityMask = d.getString("density_mask", "");
    return e;
}

/// Optional 4x4 row-major affine matrix (column vectors); must be invertible.
std::optional<std::array<double, 16>> parseTransform(const ParamDict &d) {
    const std::optional<std::vector<double>> m = d.getNumbers("transform", 16);
    if (!m) return std::nullopt;
    const std::vector<double> &a = *m;
    const double tol = 1e-9;
    if (std::abs(a[12]) > tol || std::abs(a[13]) > tol || std::abs(a[14]) > tol ||
        std::abs(a[15] - 1) > tol)
        throw d.error("transform", "last row must be 0 0 0 1 (projective transforms are not "
                                   "supported)");
    const double det = a[0] * (a[5] * a[10] - a[6] * a[9]) - a[1] * (a[4] * a[10] - a[6] * a[8]) +
                       a[2] * (a[4] * a[9] - a[5] * a[8]);
    const double rowScale = Vec3(a[0], a[1], a[2]).length() * Vec3(a[4], a[5], a[6]).length() *
                            Vec3(a[8], a[9], a[10]).length();
    if (!(std::abs(det) > 1e-12 * rowScale))
        throw d.error("transform", "is not invertible (its 3x3 part is singular)");
    std::array<double, 16> out;
    std::copy(a.begin(), a.end(), out.begin());
    out[12] = out[13] = out[14] = 0;
    out[15] = 1;
    return out;
}

VolumeDesc parseVolume(ParamDict d, const std::string &sceneDir, int frame) {
    d.describeAs("a volume");
    VolumeDesc v;
    v.keyPath = d.path();
    v.fileKey = d.requireString("file");
    if (v.fileKey.empty()) throw d.error("file", "must name a .vdb file");
    v.file = resolvePath(substituteFrame(v.fileKey, frame), sceneDir);
    v.densityGrid = d.getString("density_grid", v.densityGrid);
    if (v.densityGrid.empty()) throw d.error("density_grid", "must name a grid");
    v.densityScale = d.getDouble("density_scale", v.densityScale, ParamRange::atLeast(0));
    v.sigmaA = d.getRGB("sigma_a", v.sigmaA, ParamRange::atLeast(0));
    v.sigmaS = d.getRGB("sigma_s", v.sigmaS, ParamRange::atLeast(0));
    v.phaseG = d.getDouble("phase_g", v.phaseG, ParamRange::open(-1, 1));
    if (d.has("emission")) v.emission = parseEmission(d.child("emission"));
    v.transform = parseTransform(d);
    return v;
}

void parseSpot(const ParamDict &d, LightDesc &l) {
    l.position = d.getVec3("position", l.position);
    l.direction = d.getDirection("direction", l.direction);
    l.intensity = d.getRGB("intensity", l.intensity, ParamRange::atLeast(0));
    l.coneAngleDeg = d.getDouble("cone_angle", l.coneAngleDeg, ParamRange::openClosed(0, 90));
    // The default falloff shrinks to fit a narrow cone; an explicit one must fit.
    l.falloffAngleDeg = d.getDouble("falloff_angle", std::min(l.falloffAngleDeg, l.coneAngleDeg));
    d.requireRange("falloff_angle", l.falloffAngleDeg, ParamRange::closed(0, l.coneAngleDeg));
}

/// A quad's corner, edge_u and edge_v (quad lights and quad surfaces): non-zero, not parallel.
void parseQuadEdges(const ParamDict &d, Vec3 &corner, Vec3 &edgeU, Vec3 &edgeV) {
    corner = d.getVec3("corner", corner);
    edgeU = d.getVec3("edge_u", edgeU);
    edgeV = d.getVec3("edge_v", edgeV);
    const double lu = edgeU.length(), lv = edgeV.length();
    if (!(lu > 0)) throw d.error("edge_u", "must be non-zero");
    if (!(lv > 0)) throw d.error("edge_v", "must be non-zero");
    if (!(edgeU.cross(edgeV).length() > 1e-9 * lu * lv))
        throw d.error("edge_v", "must not be parallel to edge_u (the quad has no area)");
}

void parseQuad(const ParamDict &d, LightDesc &l) {
    parseQuadEdges(d, l.corner, l.edgeU, l.edgeV);
    l.radiance = d.getRGB("radiance", l.radiance, ParamRange::atLeast(0));
    l.visible = d.getBool("visible", l.visible);
}

LightDesc parseLight(ParamDict d) {
    const std::string type =
        d.requireEnum("type", {"directional", "point", "spot", "quad", "environment"});
    d.describeAs(withArticle(type) + " light");
    LightDesc l;
    l.keyPath = d.path();
    if (type == "directional") {
        l.type = LightDesc::Type::Directional;
        l.direction = d.getDirection("direction", l.direction);
        l.irradiance = d.getRGB("irradiance", l.irradiance, ParamRange::atLeast(0));
    } else if (type == "point") {
        l.type = LightDesc::Type::Point;
        l.position = d.getVec3("position", l.position);
        l.intensity = d.getRGB("intensity", l.intensity, ParamRange::atLeast(0));
    } else if (type == "spot") {
        l.type = LightDesc::Type::Spot;
        parseSpot(d, l);
    } else if (type == "quad") {
        l.type = LightDesc::Type::Quad;
        parseQuad(d, l);
    } else {
        l.type = LightDesc::Type::Environment;
        l.radiance = d.getRGB("radiance", l.radiance, ParamRange::atLeast(0));
        l.visible = d.getBool("visible", l.visible);
    }
    return l;
}

MaterialDesc parseMaterial(ParamDict d) {
    const std::string type = d.requireEnum("type", {"diffuse", "dielectric", "mirror", "occluder"});
    d.describeAs(withArticle(type) + " material");
    MaterialDesc m;
    if (type == "diffuse") {
        m.type = MaterialDesc::Type::Diffuse;
        m.albedo = d.getRGB("albedo", m.albedo, ParamRange::closed(0, 1));
    } else if (type == "dielectric") {
        m.type = MaterialDesc::Type::Dielectric;
        m.ior = d.getDouble("ior", m.ior, ParamRange::closed(1.0001, 4));
    } else if (type == "mirror") {
        m.type = MaterialDesc::Type::Mirror;
    } else {
        m.type = MaterialDesc::Type::Occluder;
    }
    return m;
}

SurfaceDesc parseSurface(ParamDict d, const std::string &sceneDir) {
    const std::string type = d.requireEnum("type", {"mesh", "sphere", "quad", "plane"});
    d.describeAs(withArticle(type) + " surface");
    SurfaceDesc s;
    s.keyPath = d.path();
    if (type == "mesh") {
        s.type = SurfaceDesc::Type::Mesh;
        s.fileKey = d.requireString("file");
        if (s.fileKey.empty()) throw d.error("file", "must name a mesh file (OBJ, PLY)");
        s.file = resolvePath(s.fileKey, sceneDir);
    } else if (type == "sphere") {
        s.type = SurfaceDesc::Type::Sphere;
        s.center = d.getVec3("center", s.center);
        s.radius = d.getDouble("radius", s.radius, ParamRange::above(0));
    } else if (type == "quad") {
        s.type = SurfaceDesc::Type::Quad;
        parseQuadEdges(d, s.corner, s.edgeU, s.edgeV);
    } else {
        s.type = SurfaceDesc::Type::Plane;
        s.point = d.getVec3("point", s.point);
        s.normal = d.getDirection("normal", s.normal);
    }
    s.transform = parseTransform(d);
    if (!d.has("material")) throw d.error("material", "is required (e.g. {\"type\": \"diffuse\"})");
    s.material = parseMaterial(d.child("material"));
    return s;
}

RenderSettings parseRender(ParamDict d) {
    using R = ParamRange;
    d.describeAs("the render settings");
    RenderSettings r;
    integratorFromName(d.getEnum("integrator", "photon", {"photon", "path", "single"}), r.integrator);
    r.photons = d.getInt64("photons", r.photons, R::atLeast(0));
    r.gatherK = d.getInt("gather_k", r.gatherK, R::atLeast(1));
    r.maxGatherRadius = d.getDouble("max_gather_radius", r.maxGatherRadius, R::atLeast(0));
    r.densityNormalizedGather = d.getBool("density_normalized_gather", r.densityNormalizedGather);
    const std::string envDirect =
        d.getEnum("environment_direct", "auto", {"auto", "shadow_rays", "photons", "final_gather"});
    using Env = RenderSettings::EnvironmentDirect;
    r.environmentDirect = envDirect == "shadow_rays" ? Env::ShadowRays
                          : envDirect == "photons"   ? Env::Photons
                          : envDirect == "final_gather" ? Env::FinalGather
                                                        : Env::Auto;
    r.surfaceGatherK = d.getInt("surface_gather_k", r.surfaceGatherK, R::atLeast(1));
    r.causticGatherK = d.getInt("caustic_gather_k", r.causticGatherK, R::atLeast(1));
    r.gatherPhaseOrder = d.getInt("gather_phase_order", r.gatherPhaseOrder, ParamRange::closed(-1, 4));
    r.shadowRays = d.getInt("shadow_rays", r.shadowRays, R::closed(1, 1024));
    r.shadowCache = d.getBool("shadow_cache", r.shadowCache);
    r.shadowCacheSpacing = d.getDouble("shadow_cache_spacing", r.shadowCacheSpacing, R::closed(0.05, 64));
    r.finalGather = d.getBoolOrAuto("final_gather", r.finalGather);
    r.finalGatherDirectByPhotons =
        d.getEnum("final_gather_direct", "shadow_rays", {"shadow_rays", "photons"}) == "photons";
    r.finalGatherBounces = d.getIntOrAuto("final_gather_bounces", r.finalGatherBounces,
                                          R::closed(0, RenderSettings::kMaxFinalGatherBounces));
    r.radianceCache = d.getBoolOrAuto("radiance_cache", r.radianceCache);
    r.radianceCacheSpacing = d.getDouble("radiance_cache_spacing", r.radianceCacheSpacing, R::closed(0, 8));
    if (r.radianceCacheSpacing > 0 && r.radianceCacheSpacing < 0.05)
        throw d.error("radiance_cache_spacing", "must be 0 (auto) or at least 0.05 gather radii");
    r.spp = d.getInt("spp", r.spp, R::atLeast(1));
    r.seed = uint64_t(d.getInt64("seed", (long long)r.seed, R::atLeast(0)));
    r.stepGiven = d.has("step");
    r.subdivisionsGiven = d.has("max_subdivisions");
    r.step = d.getDouble("step", r.step, R::above(0));
    r.adaptiveThreshold = d.getDouble("adaptive_threshold", r.adaptiveThreshold, R::atLeast(0));
    r.maxSubdivisions = d.getInt("max_subdivisions", r.maxSubdivisions, R::closed(0, 16));
    r.applyIntegratorDefaults();
    r.minTransmittance = d.getDouble("min_transmittance", r.minTransmittance, R::closedOpen(0, 1));
    r.maxBounces = d.getInt("max_bounces", r.maxBounces, R::atLeast(0));
    r.photonStoreProbability =
        d.getDoubleOrAuto("photon_store_probability", r.photonStoreProbability, R::openClosed(0, 1));
    r.threads = d.getInt("threads", r.threads, R::atLeast(0));
    r.photonSobol = d.getEnum("photon_sampler", "sobol", {"sobol", "independent"}) == "sobol";
    r.aovs = d.getStrings("aovs", r.aovs);
    for (size_t i = 0; i < r.aovs.size(); ++i) {
        const std::string key = "aovs[" + std::to_string(i) + "]";
        if (r.aovs[i].empty()) throw d.error(key, "must name an AOV");
        const auto earlier = r.aovs.begin() + long(i);
        if (std::find(r.aovs.begin(), earlier, r.aovs[i]) != earlier)
            throw d.error(key, "\"" + r.aovs[i] + "\" is listed twice");
    }
    return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------------------------

std::string substituteFrame(const std::string &p, int frame) {
    std::string out;
    for (size_t i = 0; i < p.size();) {
        int width = 0;
        bool zeroPad = true;
        size_t n = 0;
        if (p[i] == '#') {  // "####": zero-padded to the number of #s
            const size_t end = p.find_first_not_of('#', i);
            n = (end == std::string::npos ? p.size() : end) - i;
            out += formatFrame(frame, int(n), true);
            i += n;
        } else if (p[i] == '%' && (n = printfSpecLength(p, i, width, zeroPad)) > 0) {  // "%04d"
            out += formatFrame(frame, width, zeroPad);
            i += n;
        } else if (p.compare(i, 2, "$F") == 0) {  // Houdini "$F", "$F4"
            const bool padded = i + 2 < p.size() && p[i + 2] >= '1' && p[i + 2] <= '9';
            out += formatFrame(frame, padded ? p[i + 2] - '0' : 0, true);
            i += padded ? 3 : 2;
        } else {
            out += p[i++];
        }
    }
    return out;
}

void applyOverride(json &scene, const std::string &assignment) {
    const std::string where = "--set " + assignment;
    const size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
        throw inputError(where, "expected key.path=value (e.g. render.spp=4)");
    const std::vector<std::string> keys = splitKeyPath(assignment.substr(0, eq), where);
    json value = overrideValue(assignment.substr(eq + 1), where);

    json *node = &scene;
    std::vector<std::string> walked;
    for (const std::string &key : keys) {
        node = &overrideStep(*node, key, canonicalKeyPath(walked), where);
        walked.push_back(key);
    }
    *node = std::move(value);
}

SceneDesc parseScene(const json &scene, const std::string &sceneDir,
                     const std::string &sourceName, int frame,
                     std::map<std::string, std::vector<std::string>> *keysAsked) {
    ParamDict root(scene, "", sourceName);
    root.describeAs("the scene");
    SceneDesc desc;
    desc.path = sourceName;
    desc.camera = parseCamera(root.child("camera"));
    for (const ParamDict &v : root.children("volumes"))
        desc.volumes.push_back(parseVolume(v, sceneDir, frame));
    for (const ParamDict &l : root.children("lights")) desc.lights.push_back(parseLight(l));
    for (const ParamDict &s : root.children("surfaces"))
        desc.surfaces.push_back(parseSurface(s, sceneDir));
    desc.render = parseRender(root.child("render"));
    if (root.has("color")) {
        ParamDict c = root.child("color");
        c.describeAs("the colour settings");
        desc.color.renderingSpace = c.getString("rendering_space", desc.color.renderingSpace);
        if (desc.color.renderingSpace.empty()) throw c.error("rendering_space", "must name a colour space");
    }
    root.reportUnused();
    if (keysAsked) *keysAsked = root.keysAsked();
    return desc;
}

SceneDesc loadSceneFile(const std::string &path, int frame,
                        const std::vector<std::string> &overrides) {
    json scene = parseJsonText(readTextFile(path), path);
    for (const std::string &o : overrides) applyOverride(scene, o);
    const std::string dir = std::filesystem::path(path).parent_path().string();
    try {
        return parseScene(scene, dir, path, frame);
    } catch (const Error &e) {
        throw annotateOverride(e, path, overrides);
    }
}

}  // namespace vdbp
