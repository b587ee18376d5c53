// vdb_photon — typed parameter dictionary over the scene file's JSON (see param_dict.h).
#include "scene/param_dict.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <sstream>

namespace vdbp {

using nlohmann::json;

namespace {

/// Numbers in messages: enough digits to tell 1 from 1.0000001, no trailing zeros.
std::string formatNumber(double v) {
    std::ostringstream os;
    os.precision(12);
    os << v;
    return os.str();
}

std::string toLower(std::string s) {
    for (char &c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

/// Optimal string alignment distance (Levenshtein plus adjacent transpositions).
size_t editDistance(const std::string &a, const std::string &b) {
    const size_t n = a.size(), m = b.size();
    std::vector<std::vector<size_t>> d(n + 1, std::vector<size_t>(m + 1));
    for (size_t i = 0; i <= n; ++i) d[i][0] = i;
    for (size_t j = 0; j <= m; ++j) d[0][j] = j;
    for (size_t i = 1; i <= n; ++i) {
        for (size_t j = 1; j <= m; ++j) {
            const size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
        }
    }
    return d[n][m];
}

/// The candidate `key` is most likely a slip for (case-insensitive): the shortest one it begins
/// (a key of 3 or more characters: "phase" for "phase_g"), else the nearest within one edit per
/// four characters (at least one: "sigmaa" for "sigma_a", "fvo" for "fov"), else none — so that
/// a key the scene format does not have ("velocity_grid") is not offered one that only shares
/// its suffix ("density_grid").
std::string closestKey(const std::string &key, const std::vector<std::string> &candidates) {
    const std::string lower = toLower(key);
    std::string best;
    if (key.size() >= 3)
        for (const std::string &c : candidates)
            if (c.size() > key.size() && toLower(c).compare(0, lower.size(), lower) == 0 &&
                (best.empty() || c.size() < best.size()))
                best = c;
    if (!best.empty()) return best;
    const size_t limit = std::max<size_t>(1, key.size() / 4);
    size_t bestDistance = limit + 1;
    for (const std::string &c : candidates) {
        const size_t d = editDistance(lower, toLower(c));
        if (d >= key.size() || d >= c.size()) continue;  // nothing in common
        if (d < bestDistance) { bestDistance = d; best = c; }
    }
    return best;
}

std::string joinList(std::vector<std::string> items, bool quote) {
    std::string out;
    for (size_t i = 0; i < items.size(); ++i) {
        if (i) out += ", ";
        out += quote ? "\"" + items[i] + "\"" : items[i];
    }
    return out;
}

/// An element key for messages: ("resolution", 1) -> "resolution[1]".
std::string elementKey(const std::string &key, size_t i) {
    return key + "[" + std::to_string(i) + "]";
}

const json &emptyObject() {
    static const json kEmpty = json::object();
    return kEmpty;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Free helpers
// ---------------------------------------------------------------------------------------------

std::string joinKeyPath(const std::string &path, const std::string &key) {
    if (path.empty()) return key;
    if (key.empty()) return path;
    return path + "." + key;
}

std::string describeJson(const json &value) {
    std::string text = value.dump();
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    switch (value.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "boolean " + text;
    case json::value_t::string: return "string " + text;
    case json::value_t::array: return "array " + text;
    case json::value_t::object: return "object " + text;
    default: return "number " + text;
    }
}

bool isIgnoredKey(const std::string &key) {
    return key == "$schema" || key == "comment" || (!key.empty() && key[0] == '_');
}

// ---------------------------------------------------------------------------------------------
// ParamRange
// ---------------------------------------------------------------------------------------------

bool ParamRange::contains(double v) const {
    const bool aboveLo = loOpen ? v > lo : v >= lo;
    const bool belowHi = hiOpen ? v < hi : v <= hi;
    return aboveLo && belowHi;
}

std::string ParamRange::describe() const {
    const bool hasLo = std::isfinite(lo), hasHi = std::isfinite(hi);
    if (hasLo && !hasHi) return (loOpen ? "> " : ">= ") + formatNumber(lo);
    if (!hasLo && hasHi) return (hiOpen ? "< " : "<= ") + formatNumber(hi);
    if (!hasLo && !hasHi) return "finite";
    return std::string("in ") + (loOpen ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
           (hiOpen ? ")" : "]");
}

// ---------------------------------------------------------------------------------------------
// ParamDict: construction and the shared record of what was read
// ---------------------------------------------------------------------------------------------

/// What every dict of one tree has read, keyed by full key path.
struct ParamDict::Record {
    std::string source;
    std::map<std::string, bool> used;                       ///< path -> read as a container?
    std::map<std::string, std::vector<std::string>> asked;  ///< object path -> keys asked for
    std::map<std::string, std::string> kinds;               ///< object path -> "a volume"
};

ParamDict::ParamDict(const json &j, std::string path, std::string source)
    : ParamDict(j, std::move(path), std::make_shared<Record>()) {
    record_->source = std::move(source);
    if (!j.is_object()) throw typeError("", "an object", j);
}

ParamDict::ParamDict(const json &j, std::string path, std::shared_ptr<Record> record)
    : json_(&j), path_(std::move(path)), record_(std::move(record)) {}

std::string ParamDict::keyPath(const std::string &key) const { return joinKeyPath(path_, key); }

void ParamDict::describeAs(const std::string &kind) { record_->kinds[path_] = kind; }

std::map<std::string, std::vector<std::string>> ParamDict::keysAsked() const { return record_->asked; }

bool ParamDict::has(const std::string &key) const {
    std::vector<std::string> &asked = record_->asked[path_];
    if (std::find(asked.begin(), asked.end(), key) == asked.end()) asked.push_back(key);
    return json_->contains(key);
}

namespace {
/// Control characters from the scene's own keys and strings, escaped as in JSON ("\n",
/// "\u0001"), so that an error stays one line.
std::string escapeControls(const std::string &text) {
    std::string out;
    out.reserve(text.size());
    for (unsigned char c : text) {
        if (c >= 0x20 && c != 0x7f) {
            out += char(c);
        } else if (c == '\n') {
            out += "\\n";
        } else if (c == '\t') {
            out += "\\t";
        } else if (c == '\r') {
            out += "\\r";
        } else {
            char buf[8];
            std::snprintf(buf, sizeof(buf), "\\u%04x", unsigned(c));
            out += buf;
        }
    }
    return out;
}
}  // namespace

Error ParamDict::error(const std::string &key, const std::string &what) const {
    const std::string kp = keyPath(key);
    std::string where = record_->source;
    if (!kp.empty()) where = where.empty() ? kp : where + ": " + kp;
    if (where.empty()) where = "scene";
    return inputError(escapeControls(where), escapeControls(what));
}

Error ParamDict::typeError(const std::string &key, const std::string &expected,
                           const json &got) const {
    return error(key, "expected " + expected + ", got " + describeJson(got));
}

void ParamDict::requireRange(const std::string &key, double value, const ParamRange &r) const {
    if (!r.contains(value))
        throw error(key, "must be " + r.describe() + ", got " + formatNumber(value));
}

const json *ParamDict::lookup(const std::string &key, bool required) const {
    has(key);  // remember the name for "did you mean" suggestions
    const auto it = json_->find(key);
    if (it == json_->end()) {
        if (required) throw error(key, "missing required key");
        return nullptr;
    }
    record_->used.emplace(keyPath(key), false);
    return &*it;
}

// ---------------------------------------------------------------------------------------------
// Conversions
// ---------------------------------------------------------------------------------------------

double ParamDict::toDouble(const json &v, const std::string &key, const ParamRange &r) const {
    if (!v.is_number()) throw typeError(key, "a number", v);
    const double d = v.get<double>();
    if (!std::isfinite(d)) throw error(key, "expected a finite number, got " + formatNumber(d));
    requireRange(key, d, r);
    return d;
}

long long ParamDict::toInt(const json &v, const std::string &key, const ParamRange &r,
                           long long lo, long long hi) const {
    if (!v.is_number()) throw typeError(key, "an integer", v);
    const std::string bounds = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    long long n = 0;
    if (v.is_number_unsigned()) {
        const auto u = v.get<std::uint64_t>();
        if (u > std::uint64_t(hi)) throw error(key, "must be in " + bounds + ", got " + v.dump());
        n = (long long)u;
    } else if (v.is_number_integer()) {
        n = v.get<std::int64_t>();
    } else {
        const double d = v.get<double>();
        if (!std::isfinite(d) || d != std::floor(d)) throw typeError(key, "an integer", v);
        if (d < double(lo) || d > double(hi))
            throw error(key, "must be in " + bounds + ", got " + formatNumber(d));
        n = (long long)d;
    }
    if (n < lo || n > hi) throw error(key, "must be in " + bounds + ", got " + std::to_string(n));
    requireRange(key, double(n), r);
    return n;
}

std::string ParamDict::toEnum(const json &v, const std::string &key,
                              const std::vector<std::string> &allowed) const {
    if (!v.is_string()) throw typeError(key, "a string", v);
    const std::string s = v.get<std::string>();
    if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
        throw error(key, "must be one of " + joinList(allowed, true) + ", got " +
                             describeJson(json(s)).substr(7));  // the quoted, escaped string
    return s;
}

Vec3 ParamDict::toVec3(const json &v, const std::string &key) const {
    if (!v.is_array() || v.size() != 3) throw typeError(key, "[x, y, z]", v);
    Vec3 out;
    for (size_t i = 0; i < 3; ++i) out[int(i)] = toDouble(v[i], elementKey(key, i), {});
    return out;
}

// ---------------------------------------------------------------------------------------------
// Scalars
// ---------------------------------------------------------------------------------------------

double ParamDict::getDouble(const std::string &key, double def, const ParamRange &r) const {
    const json *v = lookup(key, false);
    return v ? toDouble(*v, key, r) : def;
}

double ParamDict::requireDouble(const std::string &key, const ParamRange &r) const {
    return toDouble(*lookup(key, true), key, r);
}

int ParamDict::getInt(const std::string &key, int def, const ParamRange &r) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    return int(toInt(*v, key, r, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
}

int ParamDict::requireInt(const std::string &key, const ParamRange &r) const {
    return int(toInt(*lookup(key, true), key, r, std::numeric_limits<int>::min(),
                     std::numeric_limits<int>::max()));
}

long long ParamDict::getInt64(const std::string &key, long long def, const ParamRange &r) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    return toInt(*v, key, r, std::numeric_limits<long long>::min(),
                 std::numeric_limits<long long>::max());
}

bool ParamDict::getBool(const std::string &key, bool def) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (!v->is_boolean()) throw typeError(key, "true or false", *v);
    return v->get<bool>();
}

std::optional<bool> ParamDict::getBoolOrAuto(const std::string &key, std::optional<bool> def) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (v->is_boolean()) return v->get<bool>();
    if (v->is_string() && v->get<std::string>() == "auto") return std::nullopt;
    throw typeError(key, "true, false or \"auto\"", *v);
}

std::optional<double> ParamDict::getDoubleOrAuto(const std::string &key, std::optional<double> def,
                                                 const ParamRange &r) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (!v->is_string()) return toDouble(*v, key, r);
    if (v->get<std::string>() == "auto") return std::nullopt;
    throw error(key, "must be a number " + r.describe() + " or \"auto\", got " + v->dump());
}

std::optional<int> ParamDict::getIntOrAuto(const std::string &key, std::optional<int> def,
                                           const ParamRange &r) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (!v->is_string())
        return int(toInt(*v, key, r, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
    if (v->get<std::string>() == "auto") return std::nullopt;
    throw error(key, "must be an integer " + r.describe() + " or \"auto\", got " + v->dump());
}

std::string ParamDict::getString(const std::string &key, const std::string &def) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (!v->is_string()) throw typeError(key, "a string", *v);
    return v->get<std::string>();
}

std::string ParamDict::requireString(const std::string &key) const {
    const json *v = lookup(key, true);
    if (!v->is_string()) throw typeError(key, "a string", *v);
    return v->get<std::string>();
}

std::string ParamDict::getEnum(const std::string &key, const std::string &def,
                               const std::vector<std::string> &allowed) const {
    const json *v = lookup(key, false);
    return v ? toEnum(*v, key, allowed) : def;
}

std::string ParamDict::requireEnum(const std::string &key,
                                   const std::vector<std::string> &allowed) const {
    const json *v = lookup(key, false);
    if (!v) throw error(key, "missing required key (one of " + joinList(allowed, true) + ")");
    return toEnum(*v, key, allowed);
}

// ---------------------------------------------------------------------------------------------
// Tuples
// ---------------------------------------------------------------------------------------------

RGB ParamDict::getRGB(const std::string &key, const RGB &def, const ParamRange &r) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (v->is_number()) return RGB(toDouble(*v, key, r));
    if (!v->is_array() || v->size() != 3) throw typeError(key, "[r, g, b] or a number", *v);
    RGB out;
    for (size_t i = 0; i < 3; ++i) out[int(i)] = toDouble((*v)[i], elementKey(key, i), r);
    return out;
}

Vec3 ParamDict::getVec3(const std::string &key, const Vec3 &def) const {
    const json *v = lookup(key, false);
    return v ? toVec3(*v, key) : def;
}

Vec3 ParamDict::requireVec3(const std::string &key) const {
    return toVec3(*lookup(key, true), key);
}

Vec3 ParamDict::getDirection(const std::string &key, const Vec3 &def) const {
    const json *v = lookup(key, false);
    const Vec3 d = v ? toVec3(*v, key) : def;
    const double len = d.length();
    if (!(len > 0) || !std::isfinite(len))
        throw error(key, "must be a non-zero direction, got " + describeJson(v ? *v : json()));
    return d / len;
}

std::optional<std::vector<double>> ParamDict::getNumbers(const std::string &key,
                                                         size_t count) const {
    const json *v = lookup(key, false);
    if (!v) return std::nullopt;
    if (!v->is_array() || v->size() != count)
        throw typeError(key, "an array of " + std::to_string(count) + " numbers", *v);
    std::vector<double> out(count);
    for (size_t i = 0; i < count; ++i) out[i] = toDouble((*v)[i], elementKey(key, i), {});
    return out;
}

std::vector<int> ParamDict::getInts(const std::string &key, const std::vector<int> &def,
                                    size_t count, const ParamRange &r) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (!v->is_array() || v->size() != count)
        throw typeError(key, "an array of " + std::to_string(count) + " integers", *v);
    std::vector<int> out(count);
    for (size_t i = 0; i < count; ++i)
        out[i] = int(toInt((*v)[i], elementKey(key, i), r, std::numeric_limits<int>::min(),
                           std::numeric_limits<int>::max()));
    return out;
}

std::vector<std::string> ParamDict::getStrings(const std::string &key,
                                               const std::vector<std::string> &def) const {
    const json *v = lookup(key, false);
    if (!v) return def;
    if (!v->is_array()) throw typeError(key, "an array of strings", *v);
    std::vector<std::string> out;
    for (size_t i = 0; i < v->size(); ++i) {
        if (!(*v)[i].is_string()) throw typeError(elementKey(key, i), "a string", (*v)[i]);
        out.push_back((*v)[i].get<std::string>());
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Nested objects
// ---------------------------------------------------------------------------------------------

ParamDict ParamDict::child(const std::string &key) const {
    const json *v = lookup(key, false);
    if (!v) return ParamDict(emptyObject(), keyPath(key), record_);
    if (!v->is_object()) throw typeError(key, "an object", *v);
    record_->used[keyPath(key)] = true;
    return ParamDict(*v, keyPath(key), record_);
}

std::vector<ParamDict> ParamDict::children(const std::string &key) const {
    const json *v = lookup(key, false);
    if (!v) return {};
    if (!v->is_array()) throw typeError(key, "an array of objects", *v);
    record_->used[keyPath(key)] = true;
    std::vector<ParamDict> out;
    for (size_t i = 0; i < v->size(); ++i) {
        const std::string element = elementKey(key, i);
        if (!(*v)[i].is_object()) throw typeError(element, "an object", (*v)[i]);
        record_->used[keyPath(element)] = true;
        out.push_back(ParamDict((*v)[i], keyPath(element), record_));
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Unused keys
// ---------------------------------------------------------------------------------------------

void ParamDict::reportUnused() const { checkUnused(*json_, path_); }

void ParamDict::checkUnused(const json &node, const std::string &path) const {
    if (node.is_object()) {
        for (const auto &item : node.items()) {
            if (isIgnoredKey(item.key())) continue;
            const auto it = record_->used.find(joinKeyPath(path, item.key()));
            if (it == record_->used.end()) throw unknownKey(path, item.key());
            if (it->second) checkUnused(item.value(), it->first);
        }
    } else if (node.is_array()) {
        for (size_t i = 0; i < node.size(); ++i) {
            const std::string element = path + "[" + std::to_string(i) + "]";
            const auto it = record_->used.find(element);
            if (it != record_->used.end() && it->second) checkUnused(node[i], element);
        }
    }
}

Error ParamDict::unknownKey(const std::string &parentPath, const std::string &key) const {
    std::vector<std::string> asked = record_->asked[parentPath];
    std::sort(asked.begin(), asked.end());
    std::string what = "unknown key";
    const auto kind = record_->kinds.find(parentPath);
    if (kind != record_->kinds.end()) what += " in " + kind->second;
    const std::string suggestion = closestKey(key, asked);
    if (!suggestion.empty())
        what += " (did you mean '" + suggestion + "'?)";
    else if (!asked.empty())
        what += " (expected one of: " + joinList(asked, false) + ")";
    std::string where = joinKeyPath(parentPath, key);
    if (!record_->source.empty()) where = record_->source + ": " + where;
    return inputError(escapeControls(where), escapeControls(what));
}

}  // namespace vdbp
