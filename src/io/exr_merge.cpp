#include "io/exr_merge.h"

#include "core/error.h"
#include "io/exr_writer.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <memory>

namespace vdbp {

namespace {

std::string boxText(const Imath::Box2i &b) {
    // As --crop writes it: x0,y0,x1,y1 with x1 and y1 exclusive.
    return std::to_string(b.min.x) + "," + std::to_string(b.min.y) + "," + std::to_string(b.max.x + 1) +
           "," + std::to_string(b.max.y + 1);
}

std::string stringAttribute(const Imf::Header &h, const char *name) {
    const auto *a = h.findTypedAttribute<Imf::StringAttribute>(name);
    return a ? a->value() : std::string();
}

/// The channel list as "name:type" pairs, for comparing tiles.
std::string channelSignature(const Imf::Header &h) {
    std::string s;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
        s += std::string(it.name()) + ":" + std::to_string(int(it.channel().type)) + " ";
    return s;
}

struct Tile {
    std::string path;
    std::unique_ptr<Imf::InputFile> file;
    Imath::Box2i data;
};

}  // namespace

MergeResult mergeExrTiles(const std::vector<std::string> &paths, const std::string &output) {
    if (paths.empty()) throw Error(kExitUsage, "merge: no tiles given");

    // Step 1: open every tile; they must come from one render.
    std::vector<Tile> tiles;
    for (const std::string &p : paths) {
        Tile t{p, nullptr, {}};
        try {
            t.file = std::make_unique<Imf::InputFile>(p.c_str());
        } catch (const std::exception &e) {
            throw inputError(p, std::string("cannot read the tile: ") + e.what());
        }
        t.data = t.file->header().dataWindow();
        tiles.push_back(std::move(t));
    }
    const Imf::Header &first = tiles[0].file->header();
    const Imath::Box2i display = first.displayWindow();
    const std::string hash = stringAttribute(first, "vdbp/image_hash");
    if (hash.empty())
        throw inputError(paths[0], "no vdbp/image_hash attribute: not a tile rendered by vdb_photon");
    for (const Tile &t : tiles) {
        const Imf::Header &h = t.file->header();
        if (stringAttribute(h, "vdbp/image_hash") != hash)
            throw inputError(t.path, "comes from a different render than " + paths[0] +
                                         " (vdbp/image_hash " + stringAttribute(h, "vdbp/image_hash") +
                                         " vs " + hash + ": another scene, frame, seed or setting)");
        if (h.displayWindow() != display)
            throw inputError(t.path, "display window " + boxText(h.displayWindow()) + " differs from " +
                                         paths[0] + "'s " + boxText(display));
        if (channelSignature(h) != channelSignature(first))
            throw inputError(t.path, "has other channels than " + paths[0] + " (" + channelSignature(h) +
                                         "vs " + channelSignature(first) + ")");
        if (t.data.min.x < display.min.x || t.data.min.y < display.min.y || t.data.max.x > display.max.x ||
            t.data.max.y > display.max.y)
            throw inputError(t.path, "data window " + boxText(t.data) + " reaches outside the display window " +
                                         boxText(display));
    }

    // Step 2: no two tiles overlap, and together they cover the display window.
    const int W = display.max.x - display.min.x + 1, H = display.max.y - display.min.y + 1;
    uint64_t covered = 0;
    for (size_t i = 0; i < tiles.size(); ++i) {
        const Imath::Box2i &a = tiles[i].data;
        covered += uint64_t(a.max.x - a.min.x + 1) * uint64_t(a.max.y - a.min.y + 1);
        for (size_t j = 0; j < i; ++j) {
            const Imath::Box2i &b = tiles[j].data;
            const Imath::Box2i both(Imath::V2i(std::max(a.min.x, b.min.x), std::max(a.min.y, b.min.y)),
                                    Imath::V2i(std::min(a.max.x, b.max.x), std::min(a.max.y, b.max.y)));
            if (!both.isEmpty())
                throw inputError(tiles[i].path, "overlaps " + tiles[j].path + " in pixels " + boxText(both) +
                                                    " (the same tile twice, or tiles of different --tile counts?)");
        }
    }
    if (covered != uint64_t(W) * uint64_t(H)) {
        // Find the first uncovered row band to name it.
        int firstY = -1, firstX = -1;
        for (int y = display.min.y; y <= display.max.y && firstY < 0; ++y)
            for (int x = display.min.x; x <= display.max.x && firstY < 0; ++x) {
                bool in = false;
                for (const Tile &t : tiles) in = in || t.data.intersects(Imath::V2i(x, y));
                if (!in) { firstX = x; firstY = y; }
            }
        throw Error(kExitBadInput, "merge: the " + std::to_string(tiles.size()) + " tiles leave " +
                                       std::to_string(uint64_t(W) * H - covered) + " of the " +
                                       std::to_string(W) + "x" + std::to_string(H) +
                                       " pixels uncovered, the first at " + std::to_string(firstX) + "," +
                                       std::to_string(firstY) + " (a tile is missing)");
    }

    // Step 3: every channel into full-frame float planes, in the tiles' own pixel types (a half
    // read as float and written back as half keeps its bits).
    struct Plane {
        std::string name;
        Imf::PixelType type;
        std::vector<float> values;
    };
    std::vector<Plane> planes;
    for (auto it = first.channels().begin(); it != first.channels().end(); ++it) {
        if (it.channel().type == Imf::UINT)
            throw inputError(paths[0], std::string("channel '") + it.name() + "' is UINT, which merge does not copy");
        planes.push_back({it.name(), it.channel().type, std::vector<float>(size_t(W) * size_t(H), 0.0f)});
    }
    auto frameBuffer = [&](std::vector<Plane> &ps) {
        Imf::FrameBuffer fb;
        for (Plane &p : ps) {
            char *base = reinterpret_cast<char *>(p.values.data()) -
                         (ptrdiff_t(display.min.y) * W + display.min.x) * ptrdiff_t(sizeof(float));
            fb.insert(p.name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * size_t(W)));
        }
        return fb;
    };
    for (Tile &t : tiles) {
        try {
            t.file->setFrameBuffer(frameBuffer(planes));
            t.file->readPixels(t.data.min.y, t.data.max.y);
        } catch (const std::exception &e) {
            throw inputError(t.path, std::string("cannot read the tile's pixels: ") + e.what());
        }
    }

    // Step 4: the header of the first tile, with the full data window, and the pixels.
    // (Built attribute by attribute: OpenEXR 3.1's Header::erase leaks the erased attribute.)
    Imf::Header header(display, display);
    for (auto it = first.begin(); it != first.end(); ++it) {
        const std::string name = it.name();
        if (name != "dataWindow" && name != "vdbp/window" && name != "vdbp/tile") header.insert(name, it.attribute());
    }
    header.insert("vdbp/merged_tiles", Imf::StringAttribute(std::to_string(tiles.size())));
    AtomicOutputFile out(output);
    try {
        Imf::FrameBuffer fb;
        std::vector<std::vector<half>> halves;
        halves.reserve(planes.size());
        for (Plane &p : planes) {
            const ptrdiff_t origin = ptrdiff_t(display.min.y) * W + display.min.x;
            if (p.type == Imf::HALF) {
                std::vector<half> &h = halves.emplace_back(p.values.size());
                for (size_t i = 0; i < h.size(); ++i) h[i] = half(p.values[i]);
                fb.insert(p.name, Imf::Slice(Imf::HALF, reinterpret_cast<char *>(h.data()) - origin * ptrdiff_t(sizeof(half)),
                                             sizeof(half), sizeof(half) * size_t(W)));
            } else {
                fb.insert(p.name, Imf::Slice(Imf::FLOAT,
                                             reinterpret_cast<char *>(p.values.data()) - origin * ptrdiff_t(sizeof(float)),
                                             sizeof(float), sizeof(float) * size_t(W)));
            }
        }
        Imf::OutputFile file(out.tempPath().c_str(), header);
        file.setFrameBuffer(fb);
        file.writePixels(H);
    } catch (const std::exception &e) {
        throw Error(kExitOutputFailure, output + ": cannot write OpenEXR file: " + e.what());
    }
    out.commit();
    return {W, H, planes.size()};
}

}  // namespace vdbp
