// Synchronisation of the modified torso motion with the reference (paper §V-C, eq. 30).
//
// Per component j of Δ = x_t,m − x_t,d (rotation vector, position), a minimum-time double-integrator
// (bang-bang) acceleration u_j = ±ẍ_s,j with the switching curve Δẋ_j = −sgn(Δx_j) √(2 |ẍ_s,j| |Δx_j|).
// Discrete end-game without chattering: on (or past) the switching curve the deceleration that stops
// exactly at zero, Δẋ²/(2|Δx|), is used (clamped to ẍ_s); once |Δx| <= ẍ_s dt² a two-step landing
// within the bound puts the component on zero and stops it there. `tol` only removes the roundoff
// left then (|Δx| and |Δẋ| dt below it: done); a larger one would discard small modifications.
#pragma once

#include "mrac/spatial.hpp"

namespace mrac {

/// The synchronising acceleration for one component (Δ̈ = u). Sets `done` when the component snaps.
double bangBang(double dx, double dxd, double a_s, double dt, double tol, bool& done);

/// The minimum time to bring (dx, dxd) to rest at zero with |u| <= a_s (the formula the test checks).
double bangBangTime(double dx, double dxd, double a_s);

}  // namespace mrac
