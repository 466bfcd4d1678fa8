#include "grainfit/cell.hpp"

#include <cmath>

namespace grainfit {

Vec3 PeriodicCell::log_strain() const {
  return {-std::log(length.x / reference_length.x), -std::log(length.y / reference_length.y),
          -std::log(length.z / reference_length.z)};
}

double PeriodicCell::volumetric_strain() const {
  const Vec3 e = log_strain();
  return e.x + e.y + e.z;
}

Vec3 PeriodicCell::affine_factor(double dt) const {
  return {std::exp(velocity_gradient.x * dt), std::exp(velocity_gradient.y * dt),
          std::exp(velocity_gradient.z * dt)};
}

void PeriodicCell::deform(double dt) { length = hadamard(length, affine_factor(dt)); }

Vec3 PeriodicCell::wrap_outside(const Vec3& p) const {
  Vec3 w;
  for (int k = 0; k < 3; ++k) {
    double v = p[k] - length[k] * std::floor(p[k] / length[k]);
    if (v >= length[k]) v -= length[k];  // floor round-off at the upper edge
    w[k] = v;
  }
  return w;
}

}  // namespace grainfit
