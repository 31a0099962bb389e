// RowSpill as a file (issue 18): PipelineOptions::trajectory_spill for mrac run and batch.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "mrac/row_spill.hpp"

namespace mrac::formats {

/// Each spill an unnamed temporary file in `folder` (Linux O_TMPFILE: no name, so nothing is left
/// behind however the process ends; where the file system has none, a file made with mkstemp and
/// unlinked at once, the same). The file is read and written with pread/pwrite (the page cache holds
/// it, not the process). Errors (the folder not writable, a full disk) throw OutputError naming the
/// folder, `what` the file holds ("the IK's trajectory", "the clip's frames") and the system's reason.
std::function<std::shared_ptr<RowSpill>()> fileRowSpills(const std::string& folder,
                                                         const std::string& what = "the IK's trajectory");

}  // namespace mrac::formats
