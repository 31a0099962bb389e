// Rows of doubles written once, in order, and read back any number of times (issue 18): where a
// whole-clip table goes instead of memory (the IK's trajectory, which the filter reads again for the
// torso preview's run and a lost clip's cuts). formats/ makes them as unnamed temporary files
// (formats::fileRowSpills); lib/ only reads and writes through this.
#pragma once

#include <cstddef>

namespace mrac {

class RowSpill {
 public:
  virtual ~RowSpill() = default;
  /// Appends n doubles. Throws std::runtime_error (naming the file) when they cannot be written.
  virtual void append(const double* x, size_t n) = 0;
  /// Reads n doubles from `offset` (counted in doubles) of what was appended. Throws likewise.
  virtual void read(size_t offset, double* x, size_t n) const = 0;
};

}  // namespace mrac
