// vdb_photon — frame lists (see frame_range.h).
#include "core/frame_range.h"

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <limits>
#include <set>

#include "core/error.h"

namespace vdbp {

namespace {

std::string trim(const std::string &s) {
    const size_t b = s.find_first_not_of(" \t");
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

/// A whole signed integer in int range starting at @p at; advances @p at. False if none.
bool readInt(const std::string &s, size_t &at, long long &out) {
    size_t i = at;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
    if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return false;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    if (i - at > 11) return false;
    out = std::strtoll(s.substr(at, i - at).c_str(), nullptr, 10);
    if (out < std::numeric_limits<int>::min() || out > std::numeric_limits<int>::max())
        return false;
    at = i;
    return true;
}

}  // namespace

std::vector<int> parseFrameRange(const std::string &text, const std::string &where) {
    const std::string shown = where + " " + text;
    if (trim(text).empty()) throw Error(kExitUsage, where + ": empty frame list (e.g. 1-100x2)");
    std::vector<int> frames;
    std::set<int> seen;
    size_t start = 0;
    while (start <= text.size()) {
        const size_t comma = text.find(',', start);
        const std::string item = trim(
            text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        start = comma == std::string::npos ? text.size() + 1 : comma + 1;
        const auto bad = [&](const std::string &why) {
            return Error(kExitUsage, shown + ": '" + item + "' " + why +
                                         " (frames are F, A-B or A-BxN, comma-separated)");
        };
        if (item.empty()) throw bad("is an empty item");

        // Step 1: F, or A-B, or A-BxN.
        size_t at = 0;
        long long first = 0, last = 0, step = 1;
        if (!readInt(item, at, first)) throw bad("is not a frame number");
        last = first;
        if (at < item.size() && item[at] == '-') {
            ++at;
            if (!readInt(item, at, last)) throw bad("does not end in a frame number");
            if (at < item.size() && item[at] == 'x') {
                ++at;
                if (!readInt(item, at, step) || step < 1)
                    throw bad("needs a step of 1 or more after x");
            }
        }
        if (at != item.size()) throw bad("has unexpected text");

        // Step 2: expand it.
        const long long dir = last >= first ? 1 : -1;
        const long long count = (last - first) * dir / step + 1;
        if (count + static_cast<long long>(frames.size()) > kMaxFrames)
            throw Error(kExitUsage,
                        shown + ": more than " + std::to_string(kMaxFrames) + " frames");
        for (long long i = 0; i < count; ++i) {
            const int f = int(first + dir * i * step);
            if (seen.insert(f).second) frames.push_back(f);
        }
    }
    return frames;
}

}  // namespace vdbp
