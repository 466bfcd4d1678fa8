// ContactModel <-> attributes of the packing's "model" group, one per field.
#include <array>

#include "h5_internal.hpp"

namespace grainfit::h5 {
namespace {

// Tripwire: a field added to ContactModel must be added to the tables below (and to the file
// format), or a restarted simulation would silently run with its default.
static_assert(sizeof(ContactModel) == 9 * sizeof(double), "ContactModel changed: update model_io.cpp");

struct DoubleField {
  const char* name;
  double ContactModel::*member;
};
constexpr std::array<DoubleField, 8> kDoubleFields{{
    {"Ec_Pa", &ContactModel::Ec_Pa},
    {"alpha_s", &ContactModel::alpha_s},
    {"alpha_r", &ContactModel::alpha_r},
    {"eta_r", &ContactModel::eta_r},
    {"friction_angle_rad", &ContactModel::friction_angle_rad},
    {"sigmaA_Pa", &ContactModel::sigmaA_Pa},
    {"alpha_tw", &ContactModel::alpha_tw},
    {"eta_tw", &ContactModel::eta_tw},
}};
constexpr const char* kFragile = "fragile_adhesion";

}  // namespace

Status write_model(hid_t obj, const std::string& where, const ContactModel& m) {
  for (const DoubleField& f : kDoubleFields)
    if (Status s = write_double_attribute(obj, where, f.name, m.*f.member); !s) return s;
  return write_int_attribute(obj, where, kFragile, m.fragile_adhesion ? 1 : 0);
}

Result<ContactModel> read_model(hid_t obj, const std::string& where) {
  ContactModel m;
  for (const DoubleField& f : kDoubleFields) {
    auto v = read_number_attribute(obj, where, f.name);
    if (!v.ok()) return v.status();
    m.*f.member = v.value();
  }
  auto fragile = read_number_attribute(obj, where, kFragile);
  if (!fragile.ok()) return fragile.status();
  if (fragile.value() != 0.0 && fragile.value() != 1.0)
    return content_error(where, std::string("attribute '") + kFragile + "' must be 0 or 1");
  m.fragile_adhesion = fragile.value() == 1.0;
  return m;
}

}  // namespace grainfit::h5
