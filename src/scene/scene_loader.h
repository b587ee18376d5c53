// vdb_photon — reading a JSON scene file into a SceneDesc.
//
// The steps, each exported for tests and for callers that build JSON themselves:
//   read the file -> parse JSON (errors give file:line:column) -> applyOverride() per --set ->
//   parseScene() (typed reads through ParamDict, range checks, unknown keys are errors).
// Nothing here opens a VDB: volume files are only named (frame substituted, path resolved).
// Every key, default and unit is documented in docs/scene-format.md.
#pragma once

#include "scene/scene_desc.h"

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

namespace vdbp {

/// @brief Read, override and parse a scene file.
/// @param path      the scene file; it also names every message ("scene.json: camera.fov: ...")
/// @param frame     substituted into volume file patterns (see substituteFrame)
/// @param overrides `--set` assignments, applied in order ("render.spp=4")
/// @throw Error (kExitBadInput) if the file is missing or unreadable, the JSON is malformed
///        ("scene.json:3:14: invalid JSON: ..."), an override is bad, or a value is invalid.
SceneDesc loadSceneFile(const std::string &path, int frame,
                        const std::vector<std::string> &overrides);

/// @brief Fill a SceneDesc from parsed JSON.
/// @param sceneDir   relative volume `file` paths are resolved against it ("" keeps them as is)
/// @param sourceName prefixes every message (usually the scene file's path)
/// @param keysAsked  when given, every key the loader asked for, by object path
///                   (ParamDict::keysAsked)
/// @throw Error (kExitBadInput) naming the key path of the first invalid or unknown key.
SceneDesc parseScene(const nlohmann::json &scene, const std::string &sceneDir,
                     const std::string &sourceName, int frame,
                     std::map<std::string, std::vector<std::string>> *keysAsked = nullptr);

/// @brief Apply one `--set` assignment, `key.path=value`, to the scene JSON.
///
/// The path is dot-separated; array elements are numbers (`volumes.0.phase_g`) or brackets
/// (`volumes[0].phase_g`). Missing object keys are created; a missing array index is an error.
/// The value is JSON (`0.5`, `[64,64]`, `"x"`); text that is not valid JSON is taken as a string.
/// @throw Error (kExitBadInput) naming the assignment.
void applyOverride(nlohmann::json &scene, const std::string &assignment);

/// @brief Put a frame number into a file name pattern.
///
/// `#`, `##`, `####`: the frame zero-padded to the number of `#`s; `%d`, `%04d`: printf style;
/// `$F`: unpadded; `$F4`: Houdini style, padded to 4 (one digit, 1-9). Negative frames keep
/// their sign ("-001"). Text without a pattern is returned unchanged.
std::string substituteFrame(const std::string &pattern, int frame);

}  // namespace vdbp
