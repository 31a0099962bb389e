// A clip's skeleton map (mrac --skeleton-map FILE, docs/mocap.md): a JSON object, landmark → the
// skeleton joint's name, or a list of candidate names (the first the skeleton has wins):
//   {"pelvis": "Root", "chest": ["UpperChest", "Chest"], "r_hand": "R_Hand", ...}
// Landmarks left out come from the naming tables (retarget.hpp).
#pragma once

#include <string>

#include "mrac/mocap/retarget.hpp"

namespace mrac::formats {

/// Limits: a map file is a few hundred bytes.
constexpr size_t kMaxSkeletonMapBytes = 1u << 20;
constexpr size_t kMaxSkeletonMapCandidates = 64;  // names per landmark
constexpr size_t kMaxJointNameLength = 256;

/// Parses the map's text; `source` names it in messages (and becomes SkeletonMap::source). Throws
/// MocapError with the source and the line: malformed JSON (nlohmann's message gives the column), not
/// an object, no landmark, a key that is not a landmark (the nearest one and every landmark), a
/// landmark given twice, a value that is not a non-empty name or a non-empty list of them.
SkeletonMap parseSkeletonMap(const std::string& text, const std::string& source);

/// Reads and parses the file `path` (a regular file of at most kMaxSkeletonMapBytes); `text`, when
/// given, receives its bytes (for their SHA-256). Throws MocapError.
SkeletonMap readSkeletonMapFile(const std::string& path, std::string* text = nullptr);

}  // namespace mrac::formats
