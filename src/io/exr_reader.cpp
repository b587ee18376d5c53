// vdb_photon — OpenEXR reading (see exr_reader.h).
#include "io/exr_reader.h"

#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include <exception>

#include "core/error.h"

namespace vdbp {

Image readExrRgba(const std::string &path) {
    try {
        Imf::InputFile file(path.c_str());
        const Imath::Box2i dw = file.header().dataWindow();
        const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
        Image img(w, h);
        for (size_t p = 0; p < size_t(w) * h; ++p) img.rgba[p * 4 + 3] = 1.0f;
        Imf::FrameBuffer fb;
        const char *names[4] = {"R", "G", "B", "A"};
        for (int c = 0; c < 4; ++c)
            fb.insert(names[c],
                      Imf::Slice::Make(Imf::FLOAT, &img.rgba[size_t(c)], dw, 4 * sizeof(float),
                                       size_t(w) * 4 * sizeof(float), 1, 1, c == 3 ? 1.0 : 0.0));
        file.setFrameBuffer(fb);
        file.readPixels(dw.min.y, dw.max.y);
        return img;
    } catch (const std::exception &e) {
        throw inputError(path, std::string("cannot read as OpenEXR: ") + e.what());
    }
}

}  // namespace vdbp
