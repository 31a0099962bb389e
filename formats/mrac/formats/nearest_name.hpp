// The known name nearest to a misspelt one, for "did you mean" in messages (robot config keys,
// subcommands): lib/mrac/nearest_name.hpp, which the core's messages use too.
#pragma once

#include "mrac/nearest_name.hpp"

namespace mrac::formats {

using mrac::closestNames;
using mrac::editDistance;
using mrac::nearestName;

}  // namespace mrac::formats
