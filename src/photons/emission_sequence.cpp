#include "photons/emission_sequence.h"

#include "core/rng.h"

#include <boost/random/sobol.hpp>

namespace vdbp {

struct EmissionSequence::Engine {
    boost::random::sobol sobol{EmissionSequence::kDims};
};

EmissionSequence::EmissionSequence(uint64_t seed) : engine_(std::make_unique<Engine>()) {
    for (int d = 0; d < kDims; ++d)
        shift_[d] = mix64(mix64(seed + 0x5eed'50b0'1000ULL) + uint64_t(d) * 0x9e3779b97f4a7c15ULL);
}

EmissionSequence::~EmissionSequence() = default;

void EmissionSequence::point(uint64_t index, double u[kDims]) {
    // Boost's seed(n) positions the generator at the sequence's point n + 1 (it leaves out the
    // all-zero point 0), so index 0 is that zero point and index i > 0 is Boost's i − 1.
    if (index > 0) engine_->sobol.seed(index - 1);
    for (int d = 0; d < kDims; ++d) {
        const uint64_t x = index > 0 ? uint64_t(engine_->sobol()) : 0;
        u[d] = double((x ^ shift_[d]) >> 11) * 0x1p-53;
    }
}

}  // namespace vdbp
