#include "core/frame_range.h"

#include "core/error.h"

#include <cctype>
#include <cstdlib>
#include <unordered_set>

namespace vdbp {

namespace {

Error rangeError(const std::string &spec, const std::string &part, const std::string &why) {
    return Error(kExitUsage, "--frames " + spec + ": '" + part + "' " + why +
                                 " (forms: 7, 1-100, 1-100x2, 1-100y2, 1-100:4, lists 1,5,10-20)");
}

/// Reads an optionally signed integer at s[i], advancing i; false when there is none.
bool readInt(const std::string &s, size_t &i, long long &out) {
    const size_t start = i;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
    const size_t digits = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    if (i == digits || i - digits > 9) { i = start; return false; }
    out = std::strtoll(s.substr(start, i - start).c_str(), nullptr, 10);
    return true;
}

/// The frames of a `first-last` range with step `step` (>0), counting down when last < first.
std::vector<long long> stepped(long long first, long long last, long long step) {
    std::vector<long long> out;
    const long long dir = last >= first ? 1 : -1;
    for (long long f = first; dir > 0 ? f <= last : f >= last; f += dir * step) out.push_back(f);
    return out;
}

}  // namespace

std::vector<int> parseFrameRange(const std::string &spec) {
    if (spec.empty()) throw Error(kExitUsage, "--frames: empty frame range");
    std::vector<int> frames;
    std::unordered_set<long long> seen;
    auto add = [&](long long f) {
        if (seen.insert(f).second) frames.push_back(int(f));
    };
    size_t pos = 0;
    while (pos <= spec.size()) {
        const size_t comma = spec.find(',', pos);
        const std::string part = spec.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
        pos = comma == std::string::npos ? spec.size() + 1 : comma + 1;
        if (part.empty()) throw rangeError(spec, part, "is empty");

        size_t i = 0;
        long long first = 0, last = 0, n = 1;
        if (!readInt(part, i, first)) throw rangeError(spec, part, "does not start with a frame number");
        if (i == part.size()) { add(first); continue; }
        if (part[i] != '-') throw rangeError(spec, part, "is not a frame or a range");
        ++i;
        if (!readInt(part, i, last)) throw rangeError(spec, part, "has no last frame after '-'");
        char mode = 'x';
        if (i < part.size()) {
            mode = part[i++];
            if (mode != 'x' && mode != 'y' && mode != ':')
                throw rangeError(spec, part, std::string("has an unknown step '") + mode + "'");
            if (!readInt(part, i, n) || n < 1) throw rangeError(spec, part, "needs a step of at least 1");
            if (i != part.size()) throw rangeError(spec, part, "has text after the step");
        }
        const long long count = (last >= first ? last - first : first - last) + 1;
        if (size_t(count) > kMaxFramesInRange || frames.size() + size_t(count) > kMaxFramesInRange * 2)
            throw rangeError(spec, part, "names more than " + std::to_string(kMaxFramesInRange) + " frames");

        if (mode == 'x') {
            for (long long f : stepped(first, last, n)) add(f);
        } else if (mode == 'y') {  // the complement of xN within the range
            std::unordered_set<long long> on;
            for (long long f : stepped(first, last, n)) on.insert(f);
            for (long long f : stepped(first, last, 1))
                if (!on.count(f)) add(f);
        } else {  // ':' staggered: xN, x(N-1), ..., x1, each frame once
            for (long long s = n; s >= 1; --s)
                for (long long f : stepped(first, last, s)) add(f);
        }
        if (frames.size() > kMaxFramesInRange)
            throw rangeError(spec, part, "brings the list over " + std::to_string(kMaxFramesInRange) + " frames");
    }
    if (frames.empty()) throw Error(kExitUsage, "--frames " + spec + ": names no frame");
    return frames;
}

}  // namespace vdbp
