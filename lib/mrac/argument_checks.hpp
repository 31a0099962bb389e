// Size checks at the public entry points of the dynamics (as Pinocchio's
// PINOCCHIO_CHECK_ARGUMENT_SIZE): a vector of the wrong size, or a Data made for another model, is
// refused with what was expected (std::invalid_argument), never read past its end. A few integer
// comparisons per call; the message is built only on failure.
#pragma once

#include <Eigen/Core>

#include "mrac/data.hpp"

namespace mrac::detail {

[[noreturn]] void argumentSizeError(const char* function, const char* argument, long got, long expected);

inline void checkSize(const char* function, const char* argument, Eigen::Index got, int expected) {
  if (got != expected) argumentSizeError(function, argument, static_cast<long>(got), expected);
}

/// data must have been made from model (Data(model)): as many bodies, as many velocity entries.
inline void checkData(const char* function, const Model& model, const Data& data) {
  checkSize(function, "data (bodies: made for another model)", static_cast<Eigen::Index>(data.Xup.size()), model.nb);
  checkSize(function, "data (velocity entries: made for another model)", data.tau.size(), model.nv);
}

}  // namespace mrac::detail
