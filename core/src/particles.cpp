#include "grainfit/particles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace grainfit {
namespace {
constexpr double kFourThirdsPi = 4.0 / 3.0 * std::numbers::pi;

template <class T>
void apply_order(std::vector<T>& v, const std::vector<std::uint32_t>& order) {
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
  v.swap(out);
}
}  // namespace

void Particles::add(const Vec3& centre, double radius_m, double density_kg_m3) {
  const double m = density_kg_m3 * kFourThirdsPi * radius_m * radius_m * radius_m;
  id.push_back(static_cast<std::uint32_t>(radius.size()));
  position.push_back(centre);
  velocity.push_back({});
  angular_velocity.push_back({});
  force.push_back({});
  torque.push_back({});
  radius.push_back(radius_m);
  mass.push_back(m);
  inv_mass.push_back(1.0 / m);
  inv_inertia.push_back(1.0 / (0.4 * m * radius_m * radius_m));
}

void Particles::set_density(double density_kg_m3) {
  for (std::size_t k = 0; k < size(); ++k) {
    const double r = radius[k];
    mass[k] = density_kg_m3 * kFourThirdsPi * r * r * r;
    inv_mass[k] = 1.0 / mass[k];
    inv_inertia[k] = 1.0 / (0.4 * mass[k] * r * r);
  }
}

double Particles::max_radius() const { return radius.empty() ? 0.0 : *std::max_element(radius.begin(), radius.end()); }
// Called on every step (the travel check): eight running minima, which the compiler keeps in one
// vector register, instead of min_element's one. A minimum does not depend on the order.
double Particles::min_radius() const {
  const std::size_t n = radius.size();
  if (n == 0) return 0.0;
  double m[8];
  std::fill(m, m + 8, radius[0]);
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8)
    for (int l = 0; l < 8; ++l) m[l] = radius[k + l] < m[l] ? radius[k + l] : m[l];
  for (; k < n; ++k) m[0] = radius[k] < m[0] ? radius[k] : m[0];
  return *std::min_element(m, m + 8);
}

double Particles::mean_diameter() const {
  if (radius.empty()) return 0.0;
  double s = 0;
  for (double r : radius) s += 2.0 * r;
  return s / static_cast<double>(radius.size());
}

double Particles::solid_volume() const {
  double s = 0;
  for (double r : radius) s += kFourThirdsPi * r * r * r;
  return s;
}

void Particles::permute(const std::vector<std::uint32_t>& order) {
  apply_order(position, order);
  apply_order(velocity, order);
  apply_order(angular_velocity, order);
  apply_order(force, order);
  apply_order(torque, order);
  apply_order(radius, order);
  apply_order(mass, order);
  apply_order(inv_mass, order);
  apply_order(inv_inertia, order);
  apply_order(id, order);
}

Status Particles::validate() const {
  const std::size_t n = radius.size();
  if (position.size() != n || velocity.size() != n || angular_velocity.size() != n ||
      force.size() != n || torque.size() != n || mass.size() != n || inv_mass.size() != n ||
      inv_inertia.size() != n || id.size() != n)
    return Status::Invalid("particle arrays have different lengths");
  for (std::size_t k = 0; k < n; ++k) {
    if (!(radius[k] > 0.0) || !std::isfinite(radius[k]))
      return Status::Invalid("particle " + std::to_string(k) + ": radius " + std::to_string(radius[k]) +
                             " m is not a positive finite number");
    if (!(mass[k] > 0.0) || !std::isfinite(mass[k]))
      return Status::Invalid("particle " + std::to_string(k) + ": mass " + std::to_string(mass[k]) +
                             " kg is not a positive finite number");
    const Vec3& x = position[k];
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
      return Status::Invalid("particle " + std::to_string(k) + ": position is not finite");
  }
  return Status::Ok();
}

}  // namespace grainfit
