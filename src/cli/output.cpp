#include "cli/output.h"

#include "core/error.h"
#include "core/log.h"
#include "core/version_config.h"
#include "io/png_writer.h"

#include <tbb/global_control.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace vdbp {

namespace {

/// FNV-1a 64 of a file's bytes, as 16 hex digits ("" when unreadable).
std::string fileHash(const std::string &path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return "";
    uint64_t h = 0xcbf29ce484222325ULL;
    char buf[1 << 14];
    while (f) {
        f.read(buf, sizeof buf);
        for (std::streamsize i = 0; i < f.gcount(); ++i) {
            h ^= uint8_t(buf[i]);
            h *= 0x100000001b3ULL;
        }
    }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", (unsigned long long)h);
    return hex;
}

std::string seconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", s);
    return buf;
}

ImageMetadata metadataFor(const RenderOptions &o, const SceneDesc &d, const OutputSetup &out,
                          const RenderRecord &rec) {
    const RenderSettings &r = d.render;
    ImageMetadata m;
    m["software"] = std::string("vdb_photon ") + VDB_PHOTON_VERSION;
    m["vdbp/command"] = o.commandLine();
    m["vdbp/scene"] = o.input;
    m["vdbp/scene_hash"] = "fnv1a64:" + fileHash(o.input);
    m["vdbp/frame"] = std::to_string(o.frame);
    m["vdbp/integrator"] = integratorName(r.integrator);
    m["vdbp/spp"] = std::to_string(r.spp);
    m["vdbp/seed"] = std::to_string(r.seed);
    m["vdbp/photons_emitted"] = std::to_string(rec.photonsEmitted);
    m["vdbp/photons_stored"] = std::to_string(rec.photonsStored);
    m["vdbp/gather_k"] = std::to_string(r.gatherK);
    m["vdbp/step_voxels"] = seconds(r.step);
    m["vdbp/time_load_s"] = seconds(rec.loadSeconds);
    m["vdbp/time_photons_s"] = seconds(rec.photonSeconds);
    m["vdbp/time_kdtree_s"] = seconds(rec.indexSeconds);
    m["vdbp/time_render_s"] = seconds(rec.renderSeconds);
    m["vdbp/ocio/config"] = out.color.configPath();
    m["vdbp/ocio/rendering_space"] = out.renderingSpace;
    m["vdbp/ocio/colorspace"] = out.outputSpace;
    for (const auto &[k, v] : rec.extra) m[k] = v;
    return m;
}

}  // namespace

OutputSetup prepareOutput(const RenderOptions &o, const SceneDesc &desc) {
    OutputSetup s{ColorManager::load(o.ocio, ""), "", "", "", "", ExrCompression::Zip};
    verbose(s.color.describe());
    if (!o.renderingSpace.empty())
        s.renderingSpace = s.color.requireRenderingSpace(o.renderingSpace, "--rendering-space");
    else
        s.renderingSpace = s.color.requireRenderingSpace(
            desc.color.renderingSpace, (desc.path.empty() ? std::string("quick look") : desc.path) +
                                           ": color.rendering_space");
    s.outputSpace = o.outputColorspace.empty()
                        ? s.renderingSpace
                        : s.color.requireColorSpace(o.outputColorspace, "--output-colorspace");
    s.display = o.display.empty() ? s.color.defaultDisplay() : o.display;
    s.view = o.view.empty() ? s.color.defaultView(s.display) : o.view;
    if (!o.preview.empty()) s.color.requireDisplayView(s.display, s.view, "--display/--view");
    const std::optional<ExrCompression> c = parseExrCompression(o.compression);
    if (!c) throw Error(kExitUsage, "render: --compression: unknown '" + o.compression + "'");
    s.compression = *c;
    checkOutputPath(o.output);
    if (!o.preview.empty()) checkOutputPath(o.preview);
    verbose("colour: rendering space '", s.renderingSpace, "', EXR in '", s.outputSpace, "'");
    return s;
}

void writeOutputs(const RenderOptions &o, const SceneDesc &desc, const OutputSetup &out,
                  Image &img, const RenderRecord &rec) {
    // The preview goes through the display/view from the rendering space.
    std::vector<uint8_t> preview;
    if (!o.preview.empty())
        preview = out.color.toDisplay8(img, out.renderingSpace, out.display, out.view);
    // Transmittance is a per-channel ratio, not a colour: it is not converted.
    out.color.convertImage(img, out.renderingSpace, out.outputSpace, {"transmittance"});

    ExrWriteOptions w;
    w.half = o.half;
    w.compression = out.compression;
    w.chromaticities = out.color.chromaticities(out.outputSpace);
    w.metadata = metadataFor(o, desc, out, rec);
    const CameraDesc &c = desc.camera;
    const ExrCameraMatrices cam =
        exrCameraMatrices(c.position, c.lookAt - c.position, c.up, c.fovDeg, c.width, c.height);
    w.worldToCamera = cam.worldToCamera;
    w.worldToNDC = cam.worldToNDC;
    // On the render's threads (renderFrame's limit): a serial ZIP write was ~0.015 s of a
    // 320x240 frame, several % of a quick preview's time.
    w.threads = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    writeExr(o.output, img, w);
    if (!o.preview.empty()) writePng(o.preview, img.width, img.height, preview, out.display == "sRGB");
}

}  // namespace vdbp
