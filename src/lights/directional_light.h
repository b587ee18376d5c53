// vdb_photon — a directional (distant) light.
//
// | key        | type | default   | units / meaning                                  |
// |------------|------|-----------|--------------------------------------------------|
// | direction  | vec3 | (0,-1,0)  | direction the light travels (normalised)         |
// | irradiance | RGB  | 1         | W/m² on a surface facing the light               |
//
// Photons (light.h, "Aiming") start uniformly on a disk across the light's direction that
// covers the bounding sphere of prepare()'s box, each carrying E·πR² (power()): aimed at the
// bounds already, and kept. (The box's own outline is tighter — for a cube the disk is 1.4×
// its outline seen along a diagonal, 2.4× face on — but needs a polygon sampler; the Blender
// smoke lit by the sun stores 1.23 photons an emitted photon as it is.)
#pragma once

#include "lights/light.h"

namespace vdbp {

class DirectionalLight : public Light {
public:
    explicit DirectionalLight(const LightDesc &d) : dir_(d.direction), E_(d.irradiance) {}
    void prepare(const Box3 &b) override;
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override { return E_ * (kPi * radius_ * radius_); }
    double fluenceAt(const Vec3 &) const override { return E_.average(); }
    PhotonEmission emitPhotonAt(const EmissionSample &s) const override;
    const char *typeName() const override { return "directional"; }
    bool isDistant() const override { return true; }
    bool parallelDirection(Vec3 &travel) const override {
        travel = dir_;
        return !E_.isBlack();
    }

private:
    Vec3 dir_;
    RGB E_;
    Vec3 center_{0, 0, 0};
    double radius_ = 0;
};

}  // namespace vdbp
