// vdb_photon — a triangle mesh from a file (OBJ, PLY, or any format assimp reads), as one
// Embree triangle geometry.
//
// | key       | type    | default  | meaning                                          |
// |-----------|---------|----------|--------------------------------------------------|
// | file      | string  | required | the mesh; relative to the scene file's directory |
// | transform | 16 nums | identity | object-to-world, row-major (like a volume's)     |
//
// Every mesh of the file is read (polygons triangulated, the file's node transforms applied),
// then moved by `transform`. Normals are the triangles' geometric normals by their winding
// (a dielectric's inside is behind them); the file's vertex normals are not used.
#pragma once

#include "surfaces/surface_desc.h"
#include "surfaces/triangles.h"

namespace vdbp {

class MeshShape : public TriangleShape {
public:
    /// @throw vdbp::Error (kExitBadInput) naming the file and the key when the file cannot be
    ///        read or holds no triangles.
    explicit MeshShape(const SurfaceDesc &d);
    const char *typeName() const override { return "mesh"; }
};

}  // namespace vdbp
