// Datasets: write an array with its unit, open one checking class, rank, shape and unit.
#include <array>
#include <type_traits>

#include "h5_internal.hpp"

namespace grainfit::h5 {

// Vec3 arrays are written and read in place as N×3 doubles.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && std::is_standard_layout_v<Vec3>,
              "Vec3 must be three packed doubles");

namespace {
std::string shape_text(std::size_t rows, std::size_t cols) {
  return cols == 0 ? std::to_string(rows) : std::to_string(rows) + "×" + std::to_string(cols);
}
}  // namespace

Status write_dataset(hid_t loc, const Context& ctx, const std::string& name, hid_t type,
                     const void* data, Shape shape, const std::string& unit) {
  const std::string where = ctx.at(name);
  const std::array<hsize_t, 2> dims{shape.rows, shape.cols};
  Handle space(H5Screate_simple(shape.cols == 0 ? 1 : 2, dims.data(), nullptr), H5Sclose);
  if (!space.valid()) return io_error(where, "cannot make a dataspace of " + shape_text(shape.rows, shape.cols));
  Handle d(H5Dcreate2(loc, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose);
  if (!d.valid()) return io_error(where, "cannot create the dataset");
  // Nothing to write for an empty array (and its data() may be null, which H5Dwrite rejects).
  if (shape.count() > 0 && H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    return io_error(where, "cannot write the dataset");
  if (Status s = write_string_attribute(d.get(), where, "unit", unit); !s) return s;
  if (!d.close()) return io_error(where, "cannot close the dataset");
  return Status::Ok();
}

Status write_vec3s(hid_t loc, const Context& ctx, const std::string& name, const std::vector<Vec3>& v,
                   const std::string& unit) {
  return write_dataset(loc, ctx, name, H5T_NATIVE_DOUBLE, v.data(), {v.size(), 3}, unit);
}

Result<OpenedDataset> open_dataset(hid_t loc, const Context& ctx, const std::string& name,
                                   H5T_class_t cls, std::size_t cols, std::size_t rows,
                                   const std::string& unit) {
  const std::string where = ctx.at(name);
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0) return content_error(where, "no such dataset");
  OpenedDataset out;
  out.dataset = Handle(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!out.dataset.valid()) return io_error(where, "cannot open as a dataset");

  Handle type(H5Dget_type(out.dataset.get()), H5Tclose);
  if (!type.valid()) return io_error(where, "cannot read the element type");
  if (H5Tget_class(type.get()) != cls)
    return content_error(where, cls == H5T_FLOAT ? "holds no floating-point numbers"
                                                 : "holds no integers");

  Handle space(H5Dget_space(out.dataset.get()), H5Sclose);
  if (!space.valid()) return io_error(where, "cannot read the shape");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  const int want_rank = cols == 0 ? 1 : 2;
  if (rank != want_rank)
    return content_error(where, "has rank " + std::to_string(rank) + ", expected " + std::to_string(want_rank));
  std::array<hsize_t, 2> dims{0, 0};
  if (H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) return io_error(where, "cannot read the shape");
  if (cols != 0 && dims[1] != cols)
    return content_error(where, "has shape " + shape_text(dims[0], dims[1]) + ", expected " +
                                    std::to_string(cols) + " columns");
  if (rows != kAnyRows && dims[0] != rows)
    return content_error(where, "has " + std::to_string(dims[0]) + " rows, expected " + std::to_string(rows));
  out.rows = static_cast<std::size_t>(dims[0]);

  // A unit differing from the expected one would be read silently in the wrong unit; files
  // written by other tools may have no unit at all, which is accepted.
  if (!unit.empty() && has_attribute(out.dataset.get(), "unit")) {
    auto u = read_string_attribute(out.dataset.get(), where, "unit");
    if (!u.ok()) return u.status();
    if (u.value() != unit) return content_error(where, "unit is '" + u.value() + "', expected '" + unit + "'");
  }
  return out;
}

Status read_dataset(const OpenedDataset& d, const Context& ctx, const std::string& name, hid_t type,
                    void* out, std::size_t count) {
  if (count == 0) return Status::Ok();
  if (H5Dread(d.dataset.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
    return io_error(ctx.at(name), "cannot read the dataset");
  return Status::Ok();
}

Status read_vec3s(hid_t loc, const Context& ctx, const std::string& name, std::size_t rows,
                  const std::string& unit, std::vector<Vec3>& out) {
  auto d = open_dataset(loc, ctx, name, H5T_FLOAT, 3, rows, unit);
  if (!d.ok()) return d.status();
  out.assign(d.value().rows, Vec3{});
  return read_dataset(d.value(), ctx, name, H5T_NATIVE_DOUBLE, out.data(), 3 * out.size());
}

}  // namespace grainfit::h5
