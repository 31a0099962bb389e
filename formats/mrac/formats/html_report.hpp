// The per-clip report as one self-contained HTML page with SVG plots drawn by mrac (no script, no
// network): ZMP and support from above, ZMP x/y over time (reference vs filtered: paper figs. 5, 8, 9),
// torso desired vs modified (fig. 6), foot ZMPs (fig. 10), foot forces (fig. 11), joint limit use.
#pragma once

#include <string>
#include <vector>

#include "mrac/pipeline/feasibility.hpp"

namespace mrac::formats {

std::string htmlReport(const Robot& robot, const ClipResult& result, const FeasibilityReport& report,
                       const std::string& clip_name);

/// One entry of a batch index page.
struct IndexEntry {
  std::string clip, report_href;
  Verdict verdict = Verdict::FeasibleAsIs;
  std::string summary;  // one line
  bool failed = false;  // the clip could not be processed (summary says why)
};
/// The batch index: every clip, sorted by verdict (failed first, then infeasible, ...).
std::string htmlIndex(std::vector<IndexEntry> entries, const std::string& title);

}  // namespace mrac::formats
