// Consistency of a Packing, checked before writing and after reading.
#include <string>

#include "h5_internal.hpp"

namespace grainfit::h5 {
namespace {

Status check_particles(const Particles& p) {
  const std::size_t n = p.radius.size();
  auto same = [n](const char* name, std::size_t size) -> Status {
    if (size == n) return Status::Ok();
    return Status::Invalid(std::string("particles/") + name + " has " + std::to_string(size) +
                           " entries, particles/radius " + std::to_string(n));
  };
  for (Status s : {same("position", p.position.size()), same("velocity", p.velocity.size()),
                   same("angular_velocity", p.angular_velocity.size()), same("force", p.force.size()),
                   same("torque", p.torque.size()), same("mass", p.mass.size()),
                   same("inv_mass", p.inv_mass.size()), same("inv_inertia", p.inv_inertia.size()),
                   same("id", p.id.size())})
    if (!s) return s;
  if (n > UINT32_MAX) return Status::Invalid("more particles than a uint32 index can hold");
  return p.validate();  // positive, finite radii and masses
}

std::string row_text(std::size_t r, const PairTable& c) {
  return "contacts row " + std::to_string(r) + " (i = " + std::to_string(c.i[r]) + ", j = " + std::to_string(c.j[r]) + ")";
}

Status check_contacts(const PairTable& c, std::size_t n_particles, bool all_touching) {
  const std::size_t m = c.i.size();
  auto same = [m](const char* name, std::size_t size) -> Status {
    if (size == m) return Status::Ok();
    return Status::Invalid(std::string("contacts/") + name + " has " + std::to_string(size) +
                           " entries, contacts/i " + std::to_string(m));
  };
  for (Status s : {same("j", c.j.size()), same("image", c.image.size()), same("flags", c.flags.size()),
                   same("shear_force", c.shear_force.size()), same("rolling_moment", c.rolling_moment.size()),
                   same("twisting_moment", c.twisting_moment.size())})
    if (!s) return s;
  bool have_previous = false;
  std::size_t previous = 0;
  for (std::size_t r = 0; r < m; ++r) {
    if (!(c.flags[r] & kTouching)) {
      if (all_touching) return Status::Invalid(row_text(r, c) + ": flags lack kTouching; only contacts are stored");
      continue;  // not written, so its indices do not matter
    }
    if (!(c.i[r] < c.j[r])) return Status::Invalid(row_text(r, c) + ": needs i < j");
    if (c.j[r] >= n_particles)
      return Status::Invalid(row_text(r, c) + ": j is not below the particle count " + std::to_string(n_particles));
    if (have_previous && !(c.i[previous] < c.i[r] || (c.i[previous] == c.i[r] && c.j[previous] < c.j[r])))
      return Status::Invalid(row_text(r, c) + ": rows must be sorted by (i, j) without repeats, after " +
                             row_text(previous, c));
    have_previous = true;
    previous = r;
  }
  return Status::Ok();
}

}  // namespace

Status check_packing_to_save(const Packing& p) {
  if (Status s = check_particles(p.particles); !s) return s;
  return check_contacts(p.contacts, p.particles.size(), false);
}

Status check_loaded_packing(const Packing& p) {
  if (Status s = check_particles(p.particles); !s) return s;
  return check_contacts(p.contacts, p.particles.size(), true);
}

}  // namespace grainfit::h5
