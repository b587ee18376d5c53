// vdb_photon_exr_to_pfm — read an OpenEXR image's R, G, B channels and write them as a PFM
// (portable float map), so that the time-against-error benchmark (tools/bench_error.py) can read
// any renderer's EXR (ours, Blender Cycles', Mitsuba's) from Python with numpy alone. Debian 12
// has no Python binding of OpenEXR.
//
//   vdb_photon_exr_to_pfm [--layer NAME] IN.exr OUT.pfm
//       writes OUT.pfm (little-endian "PF", rows bottom-up as PFM wants), prints the header's
//       string attributes as one JSON object on stdout (vdb_photon's pass times and settings
//       are there)
//
// Channels: R, G, B at the top level, else the first layer that has them (Blender's "View
// Layer.Combined.R"); with --layer, NAME.R, NAME.G, NAME.B (vdb_photon's AOVs: direct,
// indirect, emission, ...). Missing ones read as 0 (a Y-only image fills R, G, B from Y). Exit
// codes: 0 ok, 2 usage, 3 unreadable or channel-less input (or no such layer), 5 the output
// could not be written.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <Imath/ImathBox.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

namespace {

/// The prefix ("" or "Layer.") under which R, G and B (or Y) are found; "\x01" when none is.
std::string findPrefix(const Imf::ChannelList &ch) {
    if (ch.findChannel("R") || ch.findChannel("Y")) return "";
    for (auto it = ch.begin(); it != ch.end(); ++it) {
        const std::string name = it.name();
        const std::size_t dot = name.rfind('.');
        if (dot != std::string::npos && name.substr(dot + 1) == "R") return name.substr(0, dot + 1);
    }
    return "\x01";
}

}  // namespace

int main(int argc, char **argv) {
    std::string layer;
    if (argc == 5 && std::string(argv[1]) == "--layer") {
        layer = argv[2];
        argv += 2;
        argc -= 2;
    }
    if (argc != 3 || (layer.empty() && std::string(argv[1]) == "--layer")) {
        std::fprintf(stderr, "usage: vdb_photon_exr_to_pfm [--layer NAME] IN.exr OUT.pfm\n");
        return 2;
    }
    const std::string in = argv[1], out = argv[2];
    int w = 0, h = 0;
    std::vector<float> rgb;
    nlohmann::json attrs = nlohmann::json::object();
    try {
        Imf::InputFile file(in.c_str());
        const Imf::Header &hdr = file.header();
        const Imath::Box2i dw = hdr.dataWindow();
        w = dw.max.x - dw.min.x + 1;
        h = dw.max.y - dw.min.y + 1;
        const std::string prefix = layer.empty() ? findPrefix(hdr.channels()) : layer + ".";
        if (!layer.empty() && !hdr.channels().findChannel(prefix + "R")) {
            std::fprintf(stderr, "vdb_photon_exr_to_pfm: %s: no layer '%s' (no channel %sR)\n", in.c_str(),
                         layer.c_str(), prefix.c_str());
            return 3;
        }
        if (prefix == "\x01") {
            std::fprintf(stderr, "vdb_photon_exr_to_pfm: %s: no R/G/B or Y channel\n", in.c_str());
            return 3;
        }
        rgb.assign(std::size_t(w) * h * 3, 0.0f);
        const bool luminanceOnly = !hdr.channels().findChannel(prefix + "R");
        Imf::FrameBuffer fb;
        const char *names[3] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c) {
            const std::string name = prefix + (luminanceOnly ? "Y" : names[c]);
            if (!hdr.channels().findChannel(name)) continue;
            // Base pointer shifted so that (dw.min.x, dw.min.y) lands on element 0.
            char *base = reinterpret_cast<char *>(rgb.data() + c) -
                         (std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * w) * 3 *
                             std::ptrdiff_t(sizeof(float));
            fb.insert(name, Imf::Slice(Imf::FLOAT, base, 3 * sizeof(float), 3 * sizeof(float) * w));
        }
        file.setFrameBuffer(fb);
        file.readPixels(dw.min.y, dw.max.y);
        for (auto it = hdr.begin(); it != hdr.end(); ++it)
            if (const auto *s = dynamic_cast<const Imf::StringAttribute *>(&it.attribute()))
                attrs[it.name()] = s->value();
    } catch (const std::exception &e) {
        std::fprintf(stderr, "vdb_photon_exr_to_pfm: %s: %s\n", in.c_str(), e.what());
        return 3;
    }

    // PFM: "PF\n<w> <h>\n-1.0\n" (negative scale = little endian), rows from the bottom up.
    const std::string tmp = out + ".tmp";
    std::FILE *f = std::fopen(tmp.c_str(), "wb");
    bool ok = f != nullptr;
    if (ok) ok = std::fprintf(f, "PF\n%d %d\n-1.0\n", w, h) > 0;
    for (int y = h - 1; ok && y >= 0; --y)
        ok = std::fwrite(rgb.data() + std::size_t(y) * w * 3, sizeof(float), std::size_t(w) * 3, f) ==
             std::size_t(w) * 3;
    if (f && std::fclose(f) != 0) ok = false;
    if (!ok || std::rename(tmp.c_str(), out.c_str()) != 0) {
        std::remove(tmp.c_str());
        std::fprintf(stderr, "vdb_photon_exr_to_pfm: %s: could not write\n", out.c_str());
        return 5;
    }
    std::cout << attrs.dump() << "\n";
    return 0;
}
