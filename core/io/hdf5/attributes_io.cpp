// Attribute-only groups (run metadata) and the user attributes of any group.
#include "h5_internal.hpp"

namespace grainfit {

Status save_attributes(const std::string& path, const std::string& group, const Attributes& a) {
  h5::CallGuard guard;
  auto g = h5::normalize_group(group);
  if (!g.ok()) return Status::Invalid(path + ": " + g.status().message());
  if (Status s = h5::check_user_attributes(a.text, a.number); !s)
    return Status::Invalid(path + ": " + g.value() + ": " + s.message());
  auto file = h5::open_for_write(path);
  if (!file.ok()) return file.status();
  const h5::Context ctx{path, g.value()};
  Status s = [&]() -> Status {
    auto grp = h5::replace_group(file.value().get(), ctx);
    if (!grp.ok()) return grp.status();
    if (Status w = h5::write_user_attributes(grp.value().get(), ctx.here(), a.text, a.number); !w) return w;
    return h5::write_format(grp.value().get(), ctx.here(), "grainfit.attributes");
  }();
  if (!s) {
    h5::remove_group_quietly(file.value().get(), g.value());
    return s;
  }
  return h5::close_written_file(file.value(), path);
}

Result<Attributes> load_attributes(const std::string& path, const std::string& group) {
  h5::CallGuard guard;
  auto g = h5::normalize_group(group);
  if (!g.ok()) return Status::Invalid(path + ": " + g.status().message());
  auto file = h5::open_for_read(path);
  if (!file.ok()) return file.status();
  const h5::Context ctx{path, g.value()};
  auto grp = h5::open_group(file.value().get(), ctx.group, ctx.here());
  if (!grp.ok()) return grp.status();
  Attributes a;
  if (Status s = h5::read_user_attributes(grp.value().get(), ctx.here(), a.text, a.number); !s) return s;
  return a;
}

}  // namespace grainfit
