// vdb_photon — frame patterns on disk (see sequence.h).
#include "compare/sequence.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>

#include "scene/scene_loader.h"

namespace vdbp {

namespace {
/// A frame number no real pattern pads beyond: where it lands in the substituted name is
/// where the frame stands.
constexpr int kProbe = 123456789;
constexpr const char *kProbeText = "123456789";
}  // namespace

bool isFramePattern(const std::string &path) {
    return substituteFrame(path, kProbe) != path;
}

std::vector<int> framesOnDisk(const std::string &pattern) {
    namespace fs = std::filesystem;
    const fs::path p(pattern);
    const std::string namePattern = p.filename().string();
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");

    // The literal text before and after the (first) frame in the name.
    const std::string probe = substituteFrame(namePattern, kProbe);
    const size_t at = probe.find(kProbeText);
    if (at == std::string::npos) return {};
    const std::string prefix = probe.substr(0, at), suffix = probe.substr(at + 9);

    std::vector<int> frames;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.size() <= prefix.size() + suffix.size() ||
            name.compare(0, prefix.size(), prefix) != 0 ||
            name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
            continue;
        const std::string middle =
            name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
        const size_t digits = middle[0] == '-' ? 1 : 0;
        if (middle.size() == digits || middle.size() > 9 + digits ||
            !std::all_of(middle.begin() + long(digits), middle.end(),
                         [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
            continue;
        const int frame = std::stoi(middle);
        if (substituteFrame(namePattern, frame) == name) frames.push_back(frame);
    }
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    return frames;
}

}  // namespace vdbp
