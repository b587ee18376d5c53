// vdb_photon — every surface of a scene in one Embree scene, built once.
//
// All ray–surface queries (camera rays, shadow rays, photons, paths) go through intersect()
// and occluded(). The Embree device is made with its error callback registered (the first
// error is kept and reported with the surface's key when the scene is committed); queries use
// an RTCIntersectContext each (incoherent rays). A scene without surfaces builds no
// SurfaceScene at all (Scene::surfaces() is null), so it costs nothing.
//
// Thread safety: const queries may run on any number of threads at once.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "surfaces/surface_desc.h"
#include "surfaces/material.h"
#include "surfaces/shape.h"

namespace vdbp {

class SurfaceScene {
public:
    /// Builds the shapes (reading mesh files) and the Embree scene.
    /// @throw vdbp::Error (kExitBadInput) naming the surface's key or file on bad input;
    ///        (kExitRenderFailure) when Embree reports an error.
    explicit SurfaceScene(const std::vector<SurfaceDesc> &surfaces);
    ~SurfaceScene();
    SurfaceScene(const SurfaceScene &) = delete;
    SurfaceScene &operator=(const SurfaceScene &) = delete;

    /// Nearest surface along `ray` (unit direction) in (0, tMax).
    bool intersect(const Ray &ray, double tMax, SurfaceHit &hit) const;
    /// Whether any surface blocks `ray` in (0, tMax) (shadow rays).
    bool occluded(const Ray &ray, double tMax) const;

    size_t size() const { return shapes_.size(); }
    /// Bounds of the bounded shapes (planes left out).
    const Box3 &bounds() const { return bounds_; }
    /// Bounds of the bounded shapes that are not occluders (where photons matter).
    const Box3 &litBounds() const { return litBounds_; }
    /// Whether an unbounded shape (a plane) is not an occluder: light reaching it anywhere
    /// may come back (lights at a finite distance then emit everywhere, scene.cpp).
    bool hasUnboundedLit() const { return unboundedLit_; }
    bool hasDiffuse() const { return hasDiffuse_; }
    bool hasSpecular() const { return hasSpecular_; }
    const Shape &shape(size_t i) const { return *shapes_[i]; }
    const Material &material(size_t i) const { return *materials_[i]; }

    /// Embree's device error callback (public for the C callback; records the first error).
    void recordError(int code, const char *what);

private:
    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    std::vector<std::unique_ptr<Shape>> shapes_;
    std::vector<std::unique_ptr<Material>> materials_;
    std::vector<unsigned> surfaceOfGeometry_;  ///< Embree geometry id -> surface index
    Box3 bounds_, litBounds_;
    bool hasDiffuse_ = false, hasSpecular_ = false, unboundedLit_ = false;
    std::string firstError_;
};

/// A ray leaving a surface hit along `dir`, its origin nudged off the surface to the side
/// `dir` goes to (so it does not hit the same surface again at t ≈ 0).
Ray spawnRay(const SurfaceHit &hit, const Vec3 &dir);

}  // namespace vdbp
