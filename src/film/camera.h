// vdb_photon — a pinhole camera.
//
// | key        | type   | default  | meaning                                        |
// |------------|--------|----------|------------------------------------------------|
// | position   | vec3   | (0,0,5)  | eye point                                      |
// | look_at    | vec3   | (0,0,0)  | point the camera looks at                      |
// | up         | vec3   | (0,1,0)  | up hint; right = normalize(cross(forward, up)) |
// | fov        | degree | 40       | vertical field of view                         |
// | resolution | [W,H]  | 512×512  | pixels; (0,0) is the top-left pixel            |
#pragma once

#include "film/camera_desc.h"

namespace vdbp {

class Camera {
public:
    /// @throw vdbp::Error when look_at equals position or up is parallel to the view direction.
    explicit Camera(const CameraDesc &d);
    /// Ray through image-plane position (px, py) in pixels, (0,0) the top-left corner of the
    /// top-left pixel.
    Ray generateRay(double px, double py) const;
    int width() const { return w_; }
    int height() const { return h_; }

private:
    Vec3 pos_, forward_, right_, up_;
    double tanHalf_, aspect_;
    int w_, h_;
};

}  // namespace vdbp
