// vdb_photon — how deep the final gather traces before it reads the photon map.
//
// render.final_gather_bounces "auto" (photon_integrator.h's parameter table): 128 phase-sampled
// vertices when the sky is the only light and comes by the final gather's escaped rays (a vertex
// then costs one free flight), times (median σ_s·r / 2.5)² where the map's gather balls span a
// median of more than 2.5 scattering lengths, divided by (1 − |g|)² for the most anisotropic
// volume's phase function, up to 16384; else 8 where they span more than
// 1.75 scattering lengths (a dense medium, whose faces the balls would blur); else 2 where the
// media's emission is the only light; else 0. The measurements behind each number are at the
// constants in gather_depth.cpp.
#pragma once

#include <string>

namespace vdbp {

class Media;
class PhotonMap;

/// Median σ_s·r at photons spread through the map (in Morton order), r the radius of the
/// gather ball there (capped at maxRadius), σ_s averaged over channels: how many scattering
/// lengths a gather ball spans. 0 without photons.
double probeBallScatterings(const PhotonMap &map, const Media &media, int k, double maxRadius);
/// "auto" resolved from that median, whether the sky, the only light, comes by the gather,
/// whether the media's emission is the only light (no light, no sky), and the largest |g| of
/// the volumes' phase functions (Media::maxAbsPhaseG; only the sky-only count depends on it).
int autoGatherBounces(double medianBallScatterings, bool skyOnlyByGather, bool emissionOnly, double maxAbsPhaseG);
/// The rule "auto" follows, for `-v` (e.g. "8 above 1.75").
std::string autoGatherBouncesRule(bool skyOnlyByGather, bool emissionOnly);

}  // namespace vdbp
