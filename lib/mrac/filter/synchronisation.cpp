#include "mrac/filter/synchronisation.hpp"

#include <cmath>

namespace mrac {

double bangBang(double dx, double dxd, double a_s, double dt, double tol, bool& done) {
  done = false;
  if (std::abs(dx) <= tol && std::abs(dxd) * dt <= tol) {  // at rest on zero up to roundoff
    done = true;
    return 0.0;
  }
  // Landing in two steps within the bound: u1 puts Δ on zero (Δẋ = −Δx/dt), the next step's u1 = Δx/dt²
  // stops it there (both exactly, up to roundoff, under semi-implicit Euler).
  if (std::abs(dx) <= a_s * dt * dt) {
    const double u1 = -(dx / dt + dxd) / dt;
    if (std::abs(u1) <= a_s) return u1;
  }
  const double s = dx + dxd * std::abs(dxd) / (2.0 * a_s);  // > 0: above the switching curve
  if (dx * dxd < 0) {
    // Approaching zero. Decelerate once one more step at full acceleration would overshoot the
    // curve; the deceleration is the constant one that stops exactly at zero under semi-implicit
    // Euler (stopping distance v²/(2a) − |v| dt / 2), so the end-game does not chatter.
    const double vn = std::abs(dxd) + a_s * dt, dxn = std::abs(dx) - vn * dt;
    if (dxn <= 0 || vn * vn / (2.0 * dxn + vn * dt) > a_s) {
      const double a_req = dxd * dxd / (2.0 * std::abs(dx) + std::abs(dxd) * dt);
      return -std::copysign(std::min(a_req, a_s), dxd);
    }
    return -std::copysign(a_s, dx);
  }
  return -std::copysign(a_s, s);
}

double bangBangTime(double dx, double dxd, double a_s) {
  // Accelerate towards zero, then decelerate on the switching curve.
  const double s = dx + dxd * std::abs(dxd) / (2.0 * a_s);
  const double sg = s > 0 ? 1.0 : (s < 0 ? -1.0 : 0.0);
  if (sg == 0) return std::abs(dxd) / a_s;
  // u = −sg a_s until the curve: peak speed v* with v*² = a_s |s| ... from energy: v*² = dxd²/2 + a_s sg dx.
  const double vpk = std::sqrt(0.5 * dxd * dxd + a_s * sg * dx);
  return (vpk + sg * dxd) / a_s + vpk / a_s;
}

}  // namespace mrac
