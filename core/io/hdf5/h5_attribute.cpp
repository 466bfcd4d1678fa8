// Attributes: UTF-8 strings (variable length, as h5py writes them), numbers, format markers.
#include <algorithm>
#include <array>

#include "h5_internal.hpp"

namespace grainfit::h5 {
namespace {

constexpr int kFormatVersion = 1;
constexpr std::array<const char*, 3> kReserved{"format", "format_version", "columns"};

Handle utf8_string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  if (t.valid() && (H5Tset_size(t.get(), H5T_VARIABLE) < 0 || H5Tset_cset(t.get(), H5T_CSET_UTF8) < 0))
    return {};
  return t;
}

Status write_attribute(hid_t obj, const std::string& where, const std::string& name, hid_t type,
                       hid_t space, const void* data, bool empty) {
  Handle a(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) return io_error(where, "cannot create attribute '" + name + "'");
  // H5Awrite rejects a null buffer even for zero elements.
  if (!empty && H5Awrite(a.get(), type, data) < 0) return io_error(where, "cannot write attribute '" + name + "'");
  if (!a.close()) return io_error(where, "cannot close attribute '" + name + "'");
  return Status::Ok();
}

Status write_scalar(hid_t obj, const std::string& where, const std::string& name, hid_t type, const void* data) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (!space.valid()) return io_error(where, "cannot make a scalar dataspace");
  return write_attribute(obj, where, name, type, space.get(), data, false);
}

struct OpenedAttribute {
  Handle attr, type;
  H5T_class_t cls = H5T_NO_CLASS;
  hssize_t points = 0;
  bool scalar_like = false;  ///< a scalar, or a simple dataspace of one element
};

Result<OpenedAttribute> open_attribute(hid_t obj, const std::string& where, const std::string& name) {
  if (!has_attribute(obj, name)) return content_error(where, "no attribute '" + name + "'");
  OpenedAttribute o;
  o.attr = Handle(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!o.attr.valid()) return io_error(where, "cannot open attribute '" + name + "'");
  o.type = Handle(H5Aget_type(o.attr.get()), H5Tclose);
  Handle space(H5Aget_space(o.attr.get()), H5Sclose);
  if (!o.type.valid() || !space.valid()) return io_error(where, "cannot inspect attribute '" + name + "'");
  o.cls = H5Tget_class(o.type.get());
  o.points = H5Sget_simple_extent_npoints(space.get());
  const H5S_class_t kind = H5Sget_simple_extent_type(space.get());
  o.scalar_like = kind == H5S_SCALAR || (kind == H5S_SIMPLE && o.points == 1);
  return o;
}

// Reads all strings of a string attribute, variable or fixed length.
Result<std::vector<std::string>> read_strings(const OpenedAttribute& o, const std::string& where,
                                              const std::string& name) {
  if (o.cls != H5T_STRING) return content_error(where, "attribute '" + name + "' is not a string");
  const auto n = static_cast<std::size_t>(std::max<hssize_t>(o.points, 0));
  std::vector<std::string> out(n);
  if (n == 0) return out;
  const htri_t variable = H5Tis_variable_str(o.type.get());
  if (variable < 0) return io_error(where, "cannot inspect attribute '" + name + "'");
  if (variable > 0) {
    // Same character set as the file type: HDF5 does not convert between ASCII and UTF-8.
    Handle mem = utf8_string_type();
    if (!mem.valid() || H5Tset_cset(mem.get(), H5Tget_cset(o.type.get())) < 0)
      return io_error(where, "cannot make a string type");
    std::vector<char*> ptrs(n, nullptr);
    const herr_t r = H5Aread(o.attr.get(), mem.get(), ptrs.data());
    if (r < 0) return io_error(where, "cannot read attribute '" + name + "'");
    for (std::size_t k = 0; k < n; ++k) {
      if (ptrs[k] != nullptr) out[k] = ptrs[k];
      H5free_memory(ptrs[k]);
    }
    return out;
  }
  const std::size_t size = H5Tget_size(o.type.get());
  if (size == 0) return io_error(where, "cannot inspect attribute '" + name + "'");
  std::vector<char> buf(size * n);
  if (H5Aread(o.attr.get(), o.type.get(), buf.data()) < 0) return io_error(where, "cannot read attribute '" + name + "'");
  const bool space_padded = H5Tget_strpad(o.type.get()) == H5T_STR_SPACEPAD;
  for (std::size_t k = 0; k < n; ++k) {
    std::string s(buf.data() + k * size, size);
    s.resize(std::min(s.find('\0'), s.size()));
    if (space_padded) s.erase(s.find_last_not_of(' ') + 1);
    out[k] = std::move(s);
  }
  return out;
}

}  // namespace

bool is_reserved_attribute(const std::string& name) {
  return std::find(kReserved.begin(), kReserved.end(), name) != kReserved.end();
}

Status check_user_attributes(const std::map<std::string, std::string>& text,
                             const std::map<std::string, double>& number) {
  auto check_name = [](const std::string& name) -> Status {
    if (name.empty()) return Status::Invalid("attribute with an empty name");
    if (is_reserved_attribute(name)) return Status::Invalid("attribute name '" + name + "' is reserved for the file format");
    return Status::Ok();
  };
  for (const auto& [name, value] : text) {
    if (Status s = check_name(name); !s) return s;
    // A variable-length HDF5 string ends at its first NUL, so the round trip would not be exact.
    if (value.find('\0') != std::string::npos) return Status::Invalid("text attribute '" + name + "' contains a NUL character");
    if (number.count(name)) return Status::Invalid("attribute '" + name + "' is both text and number");
  }
  for (const auto& entry : number)
    if (Status s = check_name(entry.first); !s) return s;
  return Status::Ok();
}

Status write_string_attribute(hid_t obj, const std::string& where, const std::string& name,
                              const std::string& value) {
  if (value.find('\0') != std::string::npos) return Status::Invalid(where + ": attribute '" + name + "' contains a NUL character");
  Handle type = utf8_string_type();
  if (!type.valid()) return io_error(where, "cannot make a string type");
  const char* ptr = value.c_str();
  return write_scalar(obj, where, name, type.get(), &ptr);
}

Status write_string_list_attribute(hid_t obj, const std::string& where, const std::string& name,
                                   const std::vector<std::string>& values) {
  Handle type = utf8_string_type();
  const hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  if (!type.valid() || !space.valid()) return io_error(where, "cannot make a string list type");
  std::vector<const char*> ptrs;
  for (const std::string& v : values) ptrs.push_back(v.c_str());
  return write_attribute(obj, where, name, type.get(), space.get(), ptrs.data(), values.empty());
}

Status write_double_attribute(hid_t obj, const std::string& where, const std::string& name, double value) {
  return write_scalar(obj, where, name, H5T_NATIVE_DOUBLE, &value);
}

Status write_int_attribute(hid_t obj, const std::string& where, const std::string& name, int value) {
  return write_scalar(obj, where, name, H5T_NATIVE_INT, &value);
}

bool has_attribute(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

Result<std::string> read_string_attribute(hid_t obj, const std::string& where, const std::string& name) {
  auto o = open_attribute(obj, where, name);
  if (!o.ok()) return o.status();
  if (!o.value().scalar_like) return content_error(where, "attribute '" + name + "' is not a single string");
  auto v = read_strings(o.value(), where, name);
  if (!v.ok()) return v.status();
  return v.value().front();
}

Result<std::vector<std::string>> read_string_list_attribute(hid_t obj, const std::string& where,
                                                            const std::string& name) {
  auto o = open_attribute(obj, where, name);
  if (!o.ok()) return o.status();
  return read_strings(o.value(), where, name);
}

Result<double> read_number_attribute(hid_t obj, const std::string& where, const std::string& name) {
  auto o = open_attribute(obj, where, name);
  if (!o.ok()) return o.status();
  const OpenedAttribute& a = o.value();
  if ((a.cls != H5T_FLOAT && a.cls != H5T_INTEGER) || !a.scalar_like)
    return content_error(where, "attribute '" + name + "' is not a single number");
  double value = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_DOUBLE, &value) < 0) return io_error(where, "cannot read attribute '" + name + "'");
  return value;
}

Status write_user_attributes(hid_t obj, const std::string& where,
                             const std::map<std::string, std::string>& text,
                             const std::map<std::string, double>& number) {
  for (const auto& [name, value] : text)
    if (Status s = write_string_attribute(obj, where, name, value); !s) return s;
  for (const auto& [name, value] : number)
    if (Status s = write_double_attribute(obj, where, name, value); !s) return s;
  return Status::Ok();
}

namespace {
herr_t collect_name(hid_t, const char* name, const H5A_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}
}  // namespace

Status read_user_attributes(hid_t obj, const std::string& where, std::map<std::string, std::string>& text,
                            std::map<std::string, double>& number) {
  std::vector<std::string> names;
  hsize_t index = 0;
  if (H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &index, collect_name, &names) < 0)
    return io_error(where, "cannot list the attributes");
  for (const std::string& name : names) {
    if (is_reserved_attribute(name)) continue;
    H5T_class_t cls = H5T_NO_CLASS;
    {
      auto o = open_attribute(obj, where, name);
      if (!o.ok()) return o.status();
      cls = o.value().cls;
    }
    if (cls == H5T_STRING) {
      auto v = read_string_attribute(obj, where, name);
      if (!v.ok()) return v.status();
      text[name] = std::move(v).value();
    } else if (cls == H5T_FLOAT || cls == H5T_INTEGER) {
      auto v = read_number_attribute(obj, where, name);
      if (!v.ok()) return v.status();
      number[name] = v.value();
    } else {
      return content_error(where, "attribute '" + name + "' is neither a string nor a number");
    }
  }
  return Status::Ok();
}

Status write_format(hid_t obj, const std::string& where, const std::string& format) {
  if (Status s = write_string_attribute(obj, where, "format", format); !s) return s;
  return write_int_attribute(obj, where, "format_version", kFormatVersion);
}

Status check_format(hid_t obj, const std::string& where, const std::string& format) {
  if (!has_attribute(obj, "format"))
    return content_error(where, "not a " + format + " group (no 'format' attribute: incomplete, or written by another tool)");
  auto f = read_string_attribute(obj, where, "format");
  if (!f.ok()) return f.status();
  if (f.value() != format) return content_error(where, "is a '" + f.value() + "' group, expected '" + format + "'");
  auto v = read_number_attribute(obj, where, "format_version");
  if (!v.ok()) return v.status();
  if (v.value() != kFormatVersion)
    return content_error(where, "format_version " + std::to_string(v.value()) + " is not supported (this build reads " +
                                    std::to_string(kFormatVersion) + ")");
  return Status::Ok();
}

}  // namespace grainfit::h5
