#include "support/run_binary.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace vdbp::test {

std::string slurp(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

std::string shellQuote(const std::string &s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

RunResult runBinary(const TempDir &dir, const std::string &args) {
    const std::string out = dir.file(".stdout.txt"), err = dir.file(".stderr.txt");
    const std::string cmd =
        shellQuote(VDBP_BINARY) + " " + args + " >" + shellQuote(out) + " 2>" + shellQuote(err);
    const int status = std::system(cmd.c_str());
    RunResult r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    fs::remove(out);
    fs::remove(err);
    return r;
}

std::vector<std::string> dirEntries(const std::string &dir) {
    std::vector<std::string> names;
    for (const auto &e : fs::directory_iterator(dir)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
}

ExrContents readExr(const std::string &path) {
    Imf::InputFile in(path.c_str());
    const Imf::Header &h = in.header();
    ExrContents c;
    const Imath::Box2i dw = h.dataWindow();
    c.dataX0 = dw.min.x;
    c.dataY0 = dw.min.y;
    c.dataX1 = dw.max.x;
    c.dataY1 = dw.max.y;
    c.displayX1 = h.displayWindow().max.x;
    c.displayY1 = h.displayWindow().max.y;
    const int w = c.width();
    Imf::FrameBuffer fb;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
        std::vector<float> &v = c.channels[it.name()];
        v.assign(size_t(w) * size_t(c.height()), -1.0f);
        char *base = reinterpret_cast<char *>(v.data()) -
                     (ptrdiff_t(dw.min.y) * w + dw.min.x) * ptrdiff_t(sizeof(float));
        fb.insert(it.name(), Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * size_t(w)));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    for (auto it = h.begin(); it != h.end(); ++it)
        if (const auto *s = dynamic_cast<const Imf::StringAttribute *>(&it.attribute()))
            c.attributes[it.name()] = s->value();
    return c;
}

std::map<std::string, std::string> readExrChannelTypes(const std::string &path) {
    Imf::InputFile in(path.c_str());
    std::map<std::string, std::string> types;
    for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it)
        types[it.name()] = it.channel().type == Imf::HALF ? "half" : it.channel().type == Imf::FLOAT ? "float" : "uint";
    return types;
}

}  // namespace vdbp::test
