#include "support/vdb_damage.h"

#include <algorithm>
#include <random>

namespace vdbp::test {

void flipCases(const std::vector<char> &bytes, int count,
               const std::function<void(const std::vector<char> &, const std::string &)> &fn) {
    const size_t n = bytes.size();
    std::mt19937_64 rng(0x5eed0000u + n);
    for (int i = 0; i < count; ++i) {
        std::vector<char> data = bytes;
        const size_t region = i % 2 == 0 ? std::min<size_t>(n, 4096) : n;
        const int changes = i % 3 == 2 ? 8 : 1;
        std::string what = "flip";
        for (int k = 0; k < changes; ++k) {
            const size_t at = size_t(rng() % region);
            const char value = i % 5 == 4 ? char(0xff) : char(data[at] ^ char(1u << (rng() % 8)));
            data[at] = value;
            what += " " + std::to_string(at);
        }
        fn(data, what + " (case " + std::to_string(i) + ")");
    }
}

std::vector<char> flipCase(const std::vector<char> &bytes, int index) {
    std::vector<char> out;
    int i = 0;
    flipCases(bytes, index + 1, [&](const std::vector<char> &data, const std::string &) {
        if (i++ == index) out = data;
    });
    return out;
}

}  // namespace vdbp::test
