// vdb_photon — a typed parameter dictionary over the scene file's JSON.
//
// Every value the scene loader reads goes through a ParamDict, which checks the JSON type, rejects
// non-finite numbers, applies a range check and records that the key was read. After parsing,
// reportUnused() turns any key nobody read into an error naming its full key path, with a
// "did you mean" suggestion drawn from the keys that were asked for at that level:
//
//     scene.json: volumes[0].sigmaa: unknown key in a volume (did you mean 'sigma_a'?)
//     scene.json: camera.fov: expected a number, got string "wide"
//     scene.json: volumes[0].phase_g: must be in (-1, 1), got 1
//
// Keys named "$schema" or "comment", and keys beginning with '_', are allowed anywhere and ignored.
#pragma once

#include "core/error.h"
#include "core/math.h"

#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vdbp {

/// @brief An interval of allowed values, each end open or closed (infinite ends are open).
struct ParamRange {
    double lo = -kInfinity, hi = kInfinity;
    bool loOpen = true, hiOpen = true;

    static ParamRange any() { return {}; }
    static ParamRange atLeast(double lo) { return {lo, kInfinity, false, true}; }     ///< [lo, inf)
    static ParamRange above(double lo) { return {lo, kInfinity, true, true}; }        ///< (lo, inf)
    static ParamRange closed(double lo, double hi) { return {lo, hi, false, false}; } ///< [lo, hi]
    static ParamRange open(double lo, double hi) { return {lo, hi, true, true}; }     ///< (lo, hi)
    /// (lo, hi]
    static ParamRange openClosed(double lo, double hi) { return {lo, hi, true, false}; }
    /// [lo, hi)
    static ParamRange closedOpen(double lo, double hi) { return {lo, hi, false, true}; }

    bool contains(double v) const;
    /// ">= 0", "> 0", "in (0, 180)", ... for messages.
    std::string describe() const;
};

/// @brief Typed, usage-tracking view of one JSON object of the scene file.
///
/// A ParamDict refers to (does not copy) its JSON, which must outlive it and every dict made from
/// it. Dicts made by child()/children() share one record of what was read with their parent, so
/// reportUnused() on the root checks the whole tree.
/// @warning Not thread-safe: parse on one thread.
class ParamDict {
public:
    /// @param json   the object to read (an error names `path` if it is not an object)
    /// @param path   key path of `json` in the scene ("" for the root, "camera", "volumes[0]")
    /// @param source the file name that prefixes every message ("scene.json"); may be empty
    ParamDict(const nlohmann::json &json, std::string path, std::string source = "");

    /// Key path of this object ("" for the root).
    const std::string &path() const { return path_; }
    /// Key path of a key in this object: "volumes[0].sigma_s".
    std::string keyPath(const std::string &key) const;
    /// Name this object in unknown-key messages: "a volume", "a spot light".
    void describeAs(const std::string &kind);

    /// True if the key is present. Does not count as reading it, but makes `key` a known name for
    /// unknown-key suggestions.
    bool has(const std::string &key) const;

    /// @name Scalars. The get* forms return `def` when the key is absent; require* throw.
    /// @throw Error (kExitBadInput) on a wrong type, a non-finite number or a value out of range.
    ///@{
    double getDouble(const std::string &key, double def,
                     const ParamRange &range = ParamRange::any()) const;
    double requireDouble(const std::string &key, const ParamRange &range = ParamRange::any()) const;
    /// Integers also accept integral floats (1e6); the value must fit an int.
    int getInt(const std::string &key, int def, const ParamRange &range = ParamRange::any()) const;
    int requireInt(const std::string &key, const ParamRange &range = ParamRange::any()) const;
    long long getInt64(const std::string &key, long long def,
                       const ParamRange &range = ParamRange::any()) const;
    bool getBool(const std::string &key, bool def) const;
    /// true, false or the string "auto" (nullopt).
    std::optional<bool> getBoolOrAuto(const std::string &key, std::optional<bool> def) const;
    /// A number in `r`, or the string "auto" (nullopt).
    std::optional<double> getDoubleOrAuto(const std::string &key, std::optional<double> def,
                                          const ParamRange &r) const;
    /// An integer in `r`, or the string "auto" (nullopt).
    std::optional<int> getIntOrAuto(const std::string &key, std::optional<int> def, const ParamRange &r) const;
    std::string getString(const std::string &key, const std::string &def) const;
    std::string requireString(const std::string &key) const;
    /// A string that must be one of `allowed`; the error lists them.
    std::string getEnum(const std::string &key, const std::string &def,
                        const std::vector<std::string> &allowed) const;
    std::string requireEnum(const std::string &key, const std::vector<std::string> &allowed) const;
    ///@}

    /// @name Tuples.
    ///@{
    /// [r, g, b] or a single number s meaning [s, s, s]; `range` applies to each component.
    RGB getRGB(const std::string &key, const RGB &def,
               const ParamRange &range = ParamRange::any()) const;
    /// [x, y, z].
    Vec3 getVec3(const std::string &key, const Vec3 &def) const;
    Vec3 requireVec3(const std::string &key) const;
    /// [x, y, z], non-zero, returned normalized.
    Vec3 getDirection(const std::string &key, const Vec3 &def) const;
    /// Exactly `count` numbers, or nullopt if the key is absent.
    std::optional<std::vector<double>> getNumbers(const std::string &key, size_t count) const;
    /// Exactly `count` integers (each fitting an int and within `range`), or `def` if absent.
    std::vector<int> getInts(const std::string &key, const std::vector<int> &def, size_t count,
                             const ParamRange &range = ParamRange::any()) const;
    /// An array of strings (any length), or `def` if absent.
    std::vector<std::string> getStrings(const std::string &key,
                                        const std::vector<std::string> &def) const;
    ///@}

    /// @name Nested objects.
    ///@{
    /// The object under `key`; an empty dict if the key is absent.
    ParamDict child(const std::string &key) const;
    /// The objects of the array under `key` ("volumes[0]", "volumes[1]", ...); empty if absent.
    std::vector<ParamDict> children(const std::string &key) const;
    ///@}

    /// Throw if `value` (read from `key`) is outside `range`: "...: must be >= 0, got -1".
    void requireRange(const std::string &key, double value, const ParamRange &range) const;
    /// An input error naming `key` of this object (or the object itself if `key` is empty).
    Error error(const std::string &key, const std::string &what) const;
    /// Throw for the first key under this object that nobody read, naming its path.
    void reportUnused() const;
    /// Every key asked for so far (read, or looked up with has()), by the path of its object
    /// ("" the root, "volumes[0]", "volumes[0].emission"), in the order first asked: the keys
    /// the loader knows (tests/scene/test_documented_keys.cpp holds docs/scene-format.md to them).
    std::map<std::string, std::vector<std::string>> keysAsked() const;

private:
    struct Record;
    ParamDict(const nlohmann::json &json, std::string path, std::shared_ptr<Record> record);

    /// The value under `key`, marking it read; nullptr if absent and !required.
    const nlohmann::json *lookup(const std::string &key, bool required) const;
    double toDouble(const nlohmann::json &v, const std::string &key, const ParamRange &r) const;
    long long toInt(const nlohmann::json &v, const std::string &key, const ParamRange &r,
                    long long lo, long long hi) const;
    std::string toEnum(const nlohmann::json &v, const std::string &key,
                       const std::vector<std::string> &allowed) const;
    Vec3 toVec3(const nlohmann::json &v, const std::string &key) const;
    Error typeError(const std::string &key, const std::string &expected,
                    const nlohmann::json &got) const;
    void checkUnused(const nlohmann::json &node, const std::string &path) const;
    Error unknownKey(const std::string &parentPath, const std::string &key) const;

    const nlohmann::json *json_;
    std::string path_;
    std::shared_ptr<Record> record_;
};

/// Join a key onto a key path: ("volumes[0]", "sigma_s") -> "volumes[0].sigma_s".
std::string joinKeyPath(const std::string &path, const std::string &key);
/// Short description of a JSON value for messages: `string "wide"`, `number 2.5`, `array [1,2]`.
std::string describeJson(const nlohmann::json &value);
/// True for keys the dictionary ignores: "$schema", "comment", "_anything".
bool isIgnoredKey(const std::string &key);

}  // namespace vdbp
