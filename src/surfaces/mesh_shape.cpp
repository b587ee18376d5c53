#include "surfaces/mesh_shape.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <filesystem>

#include "core/error.h"

namespace vdbp {

MeshShape::MeshShape(const SurfaceDesc &d) {
    const std::string where = d.keyPath + ".file";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(d.file, ec))
        throw inputError(d.file, "no such mesh file (" + where + ")");
    Assimp::Importer importer;
    const aiScene *scene =
        importer.ReadFile(d.file, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                      aiProcess_PreTransformVertices | aiProcess_SortByPType);
    if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
        throw inputError(d.file, std::string("cannot read mesh: ") + importer.GetErrorString() +
                                     " (" + where + ")");
    const Affine m = shapeTransform(d.transform);
    for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
        const aiMesh *mesh = scene->mMeshes[k];
        const uint32_t base = uint32_t(tris_.vertices.size());
        for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
            const aiVector3D &p = mesh->mVertices[v];
            const Vec3 w = m.apply(Vec3(p.x, p.y, p.z));
            if (!std::isfinite(w.x()) || !std::isfinite(w.y()) || !std::isfinite(w.z()))
                throw inputError(d.file,
                                 "vertex " + std::to_string(v) + " is not finite (" + where + ")");
            tris_.vertices.push_back(w);
        }
        for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
            const aiFace &face = mesh->mFaces[f];
            if (face.mNumIndices != 3) continue;  // points and lines
            for (int c = 0; c < 3; ++c) tris_.indices.push_back(base + face.mIndices[c]);
        }
    }
    if (tris_.triangles() == 0) throw inputError(d.file, "mesh has no triangles (" + where + ")");
}

}  // namespace vdbp
