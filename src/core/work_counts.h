// vdb_photon — counts of the work a render did, per thread and summed: what `-v` reports and
// what the tests read to check that work a scene does not need is skipped.
#pragma once

#include <cstdint>

namespace vdbp {

struct WorkCounts {
    uint64_t densityLookups = 0;   ///< grid lookups of density (one per volume a point is in)
    uint64_t emissionLookups = 0;  ///< lookups of an emission grid
    uint64_t marchSteps = 0;       ///< camera-ray march steps (photon and single integrators)
    uint64_t shadowRays = 0;       ///< transmittance rays towards a light sample
    uint64_t shadowCacheLookups = 0; ///< ... of which read from a shadow cache (no ray traced)
    uint64_t photonQueries = 0;    ///< k-nearest-photon radiance estimates

    WorkCounts &operator+=(const WorkCounts &o) {
        densityLookups += o.densityLookups;
        emissionLookups += o.emissionLookups;
        marchSteps += o.marchSteps;
        shadowRays += o.shadowRays;
        shadowCacheLookups += o.shadowCacheLookups;
        photonQueries += o.photonQueries;
        return *this;
    }
};

}  // namespace vdbp
