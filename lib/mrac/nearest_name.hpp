// Names near a misspelt or unknown one, for "did you mean" and "closest" in messages (robot config
// keys, subcommands, skeleton joints and landmarks).
#pragma once

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

namespace mrac {

/// Edit distance (insertions, deletions, substitutions, transpositions of neighbours) between a and b.
inline size_t editDistance(const std::string& a, const std::string& b) {
  const size_t n = a.size(), m = b.size();
  std::vector<size_t> d((n + 1) * (m + 1));
  auto at = [&](size_t i, size_t j) -> size_t& { return d[i * (m + 1) + j]; };
  for (size_t i = 0; i <= n; ++i) at(i, 0) = i;
  for (size_t j = 0; j <= m; ++j) at(0, j) = j;
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j) {
      at(i, j) = std::min({at(i - 1, j) + 1, at(i, j - 1) + 1, at(i - 1, j - 1) + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        at(i, j) = std::min(at(i, j), at(i - 2, j - 2) + 1);
    }
  return at(n, m);
}

/// The name of `known` nearest to `name` when it is close (at most a third of its letters differ,
/// at least one), else empty.
inline std::string nearestName(const std::string& name, const std::vector<std::string>& known) {
  if (name.size() > 200) return {};
  std::string best;
  size_t best_d = std::max<size_t>(1, (name.size() + 2) / 3) + 1;
  for (const std::string& k : known) {
    const size_t d = editDistance(name, k);
    if (d < best_d) best_d = d, best = k;
  }
  return best;
}

/// The (at most) `count` names of `known` nearest to any of `names`, ignoring case, nearest first (ties
/// in the order of `known`); names longer than 200 characters are not compared.
inline std::vector<std::string> closestNames(const std::vector<std::string>& names,
                                             const std::vector<std::string>& known, size_t count) {
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  std::vector<std::string> wanted;
  for (const std::string& n : names)
    if (n.size() <= 200) wanted.push_back(lower(n));
  std::vector<std::pair<size_t, size_t>> ranked;  // distance, index in known
  for (size_t k = 0; k < known.size() && !wanted.empty(); ++k) {
    if (known[k].size() > 200) continue;
    const std::string kl = lower(known[k]);
    size_t d = SIZE_MAX;
    for (const std::string& w : wanted) d = std::min(d, editDistance(w, kl));
    ranked.emplace_back(d, k);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (size_t i = 0; i < ranked.size() && out.size() < count; ++i) out.push_back(known[ranked[i].second]);
  return out;
}

}  // namespace mrac
