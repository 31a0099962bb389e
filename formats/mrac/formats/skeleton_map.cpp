#include "mrac/formats/skeleton_map.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>

#include "mrac/formats/json_error_line.hpp"
#include "mrac/formats/regular_file.hpp"
#include "mrac/mocap/landmarks.hpp"
#include "mrac/nearest_name.hpp"

namespace mrac::formats {

using nlohmann::json;

namespace {

/// The line of the `nth` (0-based) occurrence of the key `"key"` followed by ':' in `text`, 0 when not
/// found (a key written with escapes).
long keyLine(const std::string& text, const std::string& key, int nth) {
  const std::string quoted = "\"" + key + "\"";
  for (size_t at = text.find(quoted); at != std::string::npos; at = text.find(quoted, at + 1)) {
    const size_t after = text.find_first_not_of(" \t\r\n", at + quoted.size());
    if (after == std::string::npos || text[after] != ':') continue;
    if (nth-- == 0) return 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  }
  return 0;
}

std::string landmarkList() {
  std::string s;
  for (int l = 0; l < kLandmarkCount; ++l) s += std::string(l ? ", " : "") + landmarkName(static_cast<Landmark>(l));
  return s;
}

}  // namespace

SkeletonMap parseSkeletonMap(const std::string& text, const std::string& source) {
  auto fail = [&](long line, const std::string& what) { throw MocapError(source, line, "skeleton map: " + what); };
  std::vector<std::string> keys;  // the top-level keys in file order, duplicates kept
  json j;
  try {
    j = json::parse(text, [&](int depth, json::parse_event_t event, json& parsed) {
      if (depth == 1 && event == json::parse_event_t::key && parsed.is_string())
        keys.push_back(parsed.get<std::string>());
      return true;
    });
  } catch (const json::parse_error& e) {
    fail(jsonErrorLine(text, e.byte, e.what()), std::string("malformed JSON: ") + e.what());
  } catch (const json::exception& e) {  // out_of_range: a number beyond double (1e999)
    fail(jsonErrorLine(text, 0, e.what()), std::string("malformed JSON: ") + e.what());
  }
  if (!j.is_object())
    fail(0, std::string("expected a JSON object landmark -> joint name (or a list of names), got ") + j.type_name());
  std::set<std::string> seen;
  for (const std::string& k : keys)
    if (!seen.insert(k).second) fail(keyLine(text, k, 1), "landmark '" + k + "' given twice");
  std::vector<std::string> landmarks;
  for (int l = 0; l < kLandmarkCount; ++l) landmarks.emplace_back(landmarkName(static_cast<Landmark>(l)));
  SkeletonMap map;
  map.source = source;
  for (const std::string& k : keys) {  // in file order (json's object sorts its keys)
    const long line = keyLine(text, k, 0);
    if (std::find(landmarks.begin(), landmarks.end(), k) == landmarks.end()) {
      const std::string near = nearestName(k, landmarks);
      fail(line, "'" + k + "' is not a landmark (" + (near.empty() ? "" : "did you mean " + near + "? ") +
                     "the landmarks: " + landmarkList() + ")");
    }
    const json& v = j[k];
    SkeletonMapEntry e{k, {}, line};
    auto name = [&](const json& n, const std::string& where) {
      if (!n.is_string()) fail(line, where + ": expected a joint name (a string), got " + n.type_name());
      const std::string s = n.get<std::string>();
      if (s.empty()) fail(line, where + ": an empty joint name");
      if (s.size() > kMaxJointNameLength)
        fail(line, where + ": a joint name of " + std::to_string(s.size()) + " characters (at most " +
                       std::to_string(kMaxJointNameLength) + ")");
      e.joints.push_back(s);
    };
    if (v.is_array()) {
      if (v.empty()) fail(line, k + ": an empty list of joint names");
      if (v.size() > kMaxSkeletonMapCandidates)
        fail(line, k + ": " + std::to_string(v.size()) + " joint names (at most " +
                       std::to_string(kMaxSkeletonMapCandidates) + ")");
      for (size_t i = 0; i < v.size(); ++i) name(v[i], k + "[" + std::to_string(i) + "]");
    } else {
      name(v, k);
    }
    map.entries.push_back(std::move(e));
  }
  if (map.entries.empty()) fail(0, "maps no landmark (the landmarks: " + landmarkList() + ")");
  return map;
}

SkeletonMap readSkeletonMapFile(const std::string& path, std::string* text_out) {
  std::string text, error;
  if (!readRegularFile(path, kMaxSkeletonMapBytes, text, error))
    throw MocapError(
        path, 0,
        "cannot read the skeleton map: " + error + " (at most " + std::to_string(kMaxSkeletonMapBytes >> 20) + " MiB)");
  SkeletonMap map = parseSkeletonMap(text, path);
  if (text_out) *text_out = std::move(text);
  return map;
}

}  // namespace mrac::formats
