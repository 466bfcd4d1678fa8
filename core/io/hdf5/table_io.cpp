// Tables (run histories): one 1-D dataset per column, the column order in a `columns` attribute.
#include <set>

#include "h5_internal.hpp"

namespace grainfit {
namespace {

using h5::Context;

constexpr const char* kFormat = "grainfit.table";

Status check_table(const Table& t) {
  if (t.units.size() != t.names.size() || t.columns.size() != t.names.size())
    return Status::Invalid("table has " + std::to_string(t.names.size()) + " names, " + std::to_string(t.units.size()) +
                           " units and " + std::to_string(t.columns.size()) + " columns");
  std::set<std::string> seen;
  for (std::size_t k = 0; k < t.names.size(); ++k) {
    const std::string& name = t.names[k];
    // Each name becomes an HDF5 link name: '/' would make it a path, "." is the group itself.
    if (name.empty() || name == "." || name.find('/') != std::string::npos)
      return Status::Invalid("column " + std::to_string(k) + ": name '" + name + "' is empty, '.', or has a '/'");
    if (!seen.insert(name).second) return Status::Invalid("column name '" + name + "' appears twice");
    if (t.units[k].find('\0') != std::string::npos) return Status::Invalid("column '" + name + "': unit contains a NUL");
    if (t.columns[k].size() != t.columns[0].size())
      return Status::Invalid("column '" + name + "' has " + std::to_string(t.columns[k].size()) + " rows, column '" +
                             t.names[0] + "' " + std::to_string(t.columns[0].size()));
  }
  return Status::Ok();
}

Status write_table(hid_t file, const Context& ctx, const Table& t, const std::map<std::string, std::string>& attrs) {
  auto g = h5::replace_group(file, ctx);
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  for (std::size_t k = 0; k < t.names.size(); ++k)
    if (Status s = h5::write_array(id, ctx, t.names[k], t.columns[k], t.units[k]); !s) return s;
  if (Status s = h5::write_string_list_attribute(id, ctx.here(), "columns", t.names); !s) return s;
  if (Status s = h5::write_user_attributes(id, ctx.here(), attrs, {}); !s) return s;
  return h5::write_format(id, ctx.here(), kFormat);
}

Result<Table> read_table(hid_t file, const Context& ctx) {
  auto g = h5::open_group(file, ctx.group, ctx.here());
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  if (Status s = h5::check_format(id, ctx.here(), kFormat); !s) return s;
  auto names = h5::read_string_list_attribute(id, ctx.here(), "columns");
  if (!names.ok()) return names.status();
  Table t;
  t.names = std::move(names).value();
  // Names come from the file: check them before they are used as dataset paths.
  if (Status s = check_table({t.names, std::vector<std::string>(t.names.size()),
                              std::vector<std::vector<double>>(t.names.size())});
      !s)
    return h5::content_error(ctx.here(), "attribute 'columns': " + s.message());
  std::size_t rows = h5::kAnyRows;  // set by the first column, then every column must match
  for (const std::string& name : t.names) {
    auto d = h5::open_dataset(id, ctx, name, H5T_FLOAT, 0, rows, "");
    if (!d.ok()) return d.status();
    rows = d.value().rows;
    auto unit = h5::read_string_attribute(d.value().dataset.get(), ctx.at(name), "unit");
    if (!unit.ok()) return unit.status();
    t.units.push_back(std::move(unit).value());
    std::vector<double>& column = t.columns.emplace_back(rows);
    if (Status s = h5::read_dataset(d.value(), ctx, name, H5T_NATIVE_DOUBLE, column.data(), rows); !s) return s;
  }
  return t;
}

}  // namespace

Status save_table(const std::string& path, const std::string& group, const Table& t,
                  const std::map<std::string, std::string>& attrs) {
  h5::CallGuard guard;
  auto g = h5::normalize_group(group);
  if (!g.ok()) return Status::Invalid(path + ": " + g.status().message());
  if (Status s = check_table(t); !s) return Status::Invalid(path + ": " + g.value() + ": " + s.message());
  if (Status s = h5::check_user_attributes(attrs, {}); !s) return Status::Invalid(path + ": " + g.value() + ": " + s.message());
  auto file = h5::open_for_write(path);
  if (!file.ok()) return file.status();
  if (Status s = write_table(file.value().get(), {path, g.value()}, t, attrs); !s) {
    h5::remove_group_quietly(file.value().get(), g.value());
    return s;
  }
  return h5::close_written_file(file.value(), path);
}

Result<Table> load_table(const std::string& path, const std::string& group) {
  h5::CallGuard guard;
  auto g = h5::normalize_group(group);
  if (!g.ok()) return Status::Invalid(path + ": " + g.status().message());
  auto file = h5::open_for_read(path);
  if (!file.ok()) return file.status();
  return read_table(file.value().get(), {path, g.value()});
}

}  // namespace grainfit
