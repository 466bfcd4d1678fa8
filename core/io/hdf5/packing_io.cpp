// Packings: save into a group of a shared file, load with checks, atomic checkpoint files.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <tuple>

#include "h5_internal.hpp"

namespace grainfit {
namespace {

using h5::Context;
using h5::Handle;

constexpr const char* kFormat = "grainfit.packing";

// Tripwires: a field added to one of these structs must be added to the file format, or a
// restart would silently lose it. (Contact arrays written per step, force_on_j and torque,
// and the gather index with its version, are rebuilt by the engine and deliberately not stored.)
static_assert(sizeof(Particles) == 10 * sizeof(std::vector<double>), "Particles changed: update packing_io.cpp");
static_assert(sizeof(PeriodicCell) == 3 * sizeof(Vec3), "PeriodicCell changed: update packing_io.cpp");
static_assert(sizeof(PairTable) == 11 * sizeof(std::vector<double>) + sizeof(std::uint64_t),
              "PairTable changed: update packing_io.cpp");

Status write_particles(hid_t parent, const Context& ctx, const Particles& p) {
  auto g = h5::create_group(parent, "particles", ctx.here());
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  for (Status s : {h5::write_vec3s(id, ctx, "position", p.position, "m"),
                   h5::write_vec3s(id, ctx, "velocity", p.velocity, "m/s"),
                   h5::write_vec3s(id, ctx, "angular_velocity", p.angular_velocity, "rad/s"),
                   h5::write_vec3s(id, ctx, "force", p.force, "N"),
                   h5::write_vec3s(id, ctx, "torque", p.torque, "N·m"),
                   h5::write_array(id, ctx, "radius", p.radius, "m"),
                   h5::write_array(id, ctx, "mass", p.mass, "kg"),
                   h5::write_array(id, ctx, "inv_mass", p.inv_mass, "1/kg"),
                   h5::write_array(id, ctx, "inv_inertia", p.inv_inertia, "1/(kg·m²)"),
                   h5::write_array(id, ctx, "id", p.id, "1")})
    if (!s) return s;
  return Status::Ok();
}

Status write_cell(hid_t parent, const Context& ctx, const PeriodicCell& c) {
  auto g = h5::create_group(parent, "cell", ctx.here());
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  auto vec = [&](const char* name, const Vec3& v, const char* unit) {
    return h5::write_dataset(id, ctx, name, H5T_NATIVE_DOUBLE, &v, {3, 0}, unit);
  };
  for (Status s : {vec("length", c.length, "m"), vec("reference_length", c.reference_length, "m"),
                   vec("velocity_gradient", c.velocity_gradient, "1/s")})
    if (!s) return s;
  return Status::Ok();
}

// Only the touching rows: the others hold no history and the next rebuild recreates them.
Status write_contacts(hid_t parent, const Context& ctx, const PairTable& c) {
  auto g = h5::create_group(parent, "contacts", ctx.here());
  if (!g.ok()) return g.status();
  PairTable t;
  std::vector<std::int8_t> image;
  for (std::size_t r = 0; r < c.size(); ++r) {
    if (!(c.flags[r] & kTouching)) continue;
    t.i.push_back(c.i[r]);
    t.j.push_back(c.j[r]);
    for (int k = 0; k < 3; ++k) image.push_back(c.image[r][k]);  // [3] is padding, always 0
    t.flags.push_back(c.flags[r]);
    t.shear_force.push_back(c.shear_force[r]);
    t.rolling_moment.push_back(c.rolling_moment[r]);
    t.twisting_moment.push_back(c.twisting_moment[r]);
  }
  const hid_t id = g.value().get();
  for (Status s : {h5::write_array(id, ctx, "i", t.i, "1"), h5::write_array(id, ctx, "j", t.j, "1"),
                   h5::write_dataset(id, ctx, "image", H5T_NATIVE_INT8, image.data(), {t.i.size(), 3}, "1"),
                   h5::write_array(id, ctx, "flags", t.flags, "1"),
                   h5::write_vec3s(id, ctx, "shear_force", t.shear_force, "N"),
                   h5::write_vec3s(id, ctx, "rolling_moment", t.rolling_moment, "N·m"),
                   h5::write_array(id, ctx, "twisting_moment", t.twisting_moment, "N·m")})
    if (!s) return s;
  return Status::Ok();
}

// The whole group; the format marker goes last so that a half-written group is recognisable.
Status write_packing(hid_t file, const Context& ctx, const Packing& p) {
  auto g = h5::replace_group(file, ctx);
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  if (Status s = write_particles(id, ctx.sub("particles"), p.particles); !s) return s;
  if (Status s = write_cell(id, ctx.sub("cell"), p.cell); !s) return s;
  if (Status s = write_contacts(id, ctx.sub("contacts"), p.contacts); !s) return s;
  const Context model = ctx.sub("model");
  auto mg = h5::create_group(id, "model", model.here());
  if (!mg.ok()) return mg.status();
  if (Status s = h5::write_model(mg.value().get(), model.here(), p.model); !s) return s;
  if (Status s = h5::write_user_attributes(id, ctx.here(), p.text_attributes, p.number_attributes); !s) return s;
  return h5::write_format(id, ctx.here(), kFormat);
}

Status read_particles(hid_t parent, const Context& ctx, Particles& p) {
  auto g = h5::open_group(parent, "particles", ctx.here());
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  if (Status s = h5::read_array(id, ctx, "radius", h5::kAnyRows, "m", p.radius); !s) return s;
  const std::size_t n = p.radius.size();
  for (Status s : {h5::read_vec3s(id, ctx, "position", n, "m", p.position),
                   h5::read_vec3s(id, ctx, "velocity", n, "m/s", p.velocity),
                   h5::read_vec3s(id, ctx, "angular_velocity", n, "rad/s", p.angular_velocity),
                   h5::read_vec3s(id, ctx, "force", n, "N", p.force),
                   h5::read_vec3s(id, ctx, "torque", n, "N·m", p.torque),
                   h5::read_array(id, ctx, "mass", n, "kg", p.mass),
                   h5::read_array(id, ctx, "inv_mass", n, "1/kg", p.inv_mass),
                   h5::read_array(id, ctx, "inv_inertia", n, "1/(kg·m²)", p.inv_inertia),
                   h5::read_array(id, ctx, "id", n, "1", p.id)})
    if (!s) return s;  // the first failure; the reads after it found nothing new to report
  return Status::Ok();
}

Status read_cell(hid_t parent, const Context& ctx, PeriodicCell& c) {
  auto g = h5::open_group(parent, "cell", ctx.here());
  if (!g.ok()) return g.status();
  for (auto [name, unit, target] : {std::tuple{"length", "m", &c.length},
                                    std::tuple{"reference_length", "m", &c.reference_length},
                                    std::tuple{"velocity_gradient", "1/s", &c.velocity_gradient}}) {
    std::vector<double> v;
    if (Status s = h5::read_array(g.value().get(), ctx, name, 3, unit, v); !s) return s;
    *target = Vec3{v[0], v[1], v[2]};
  }
  return Status::Ok();
}

Status read_contacts(hid_t parent, const Context& ctx, PairTable& c) {
  auto g = h5::open_group(parent, "contacts", ctx.here());
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  std::vector<std::uint32_t> i;
  if (Status s = h5::read_array(id, ctx, "i", h5::kAnyRows, "1", i); !s) return s;
  const std::size_t m = i.size();
  c.resize(m);  // also sizes force_on_j and torque (zero) to match
  c.i = std::move(i);
  std::vector<std::int8_t> image(3 * m);
  auto opened_image = h5::open_dataset(id, ctx, "image", H5T_INTEGER, 3, m, "1");
  if (!opened_image.ok()) return opened_image.status();
  if (Status s = h5::read_dataset(opened_image.value(), ctx, "image", H5T_NATIVE_INT8, image.data(), image.size()); !s)
    return s;
  for (std::size_t r = 0; r < m; ++r) c.image[r] = {image[3 * r], image[3 * r + 1], image[3 * r + 2], 0};
  for (Status s : {h5::read_array(id, ctx, "j", m, "1", c.j), h5::read_array(id, ctx, "flags", m, "1", c.flags),
                   h5::read_vec3s(id, ctx, "shear_force", m, "N", c.shear_force),
                   h5::read_vec3s(id, ctx, "rolling_moment", m, "N·m", c.rolling_moment),
                   h5::read_array(id, ctx, "twisting_moment", m, "N·m", c.twisting_moment)})
    if (!s) return s;
  return Status::Ok();
}

Result<Packing> read_packing(hid_t file, const Context& ctx) {
  auto g = h5::open_group(file, ctx.group, ctx.here());
  if (!g.ok()) return g.status();
  const hid_t id = g.value().get();
  if (Status s = h5::check_format(id, ctx.here(), kFormat); !s) return s;
  Packing p;
  if (Status s = read_particles(id, ctx.sub("particles"), p.particles); !s) return s;
  if (Status s = read_cell(id, ctx.sub("cell"), p.cell); !s) return s;
  if (Status s = read_contacts(id, ctx.sub("contacts"), p.contacts); !s) return s;
  const Context model = ctx.sub("model");
  auto mg = h5::open_group(id, "model", model.here());
  if (!mg.ok()) return mg.status();
  auto m = h5::read_model(mg.value().get(), model.here());
  if (!m.ok()) return m.status();
  p.model = m.value();
  if (Status s = h5::read_user_attributes(id, ctx.here(), p.text_attributes, p.number_attributes); !s) return s;
  if (Status s = h5::check_loaded_packing(p); !s) return h5::content_error(ctx.here(), s.message());
  return p;
}

// Checks the arguments of a save; on success `group` is normalised.
Status prepare_save(const std::string& path, std::string& group, const Packing& p) {
  auto g = h5::normalize_group(group);
  if (!g.ok()) return Status::Invalid(path + ": " + g.status().message());
  group = g.value();
  if (Status s = h5::check_packing_to_save(p); !s) return Status::Invalid(path + ": " + group + ": " + s.message());
  return h5::check_user_attributes(p.text_attributes, p.number_attributes);
}

// Flushes a closed file's data to the disk, so the rename below publishes complete contents.
Status sync_file(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), O_RDONLY | (directory ? O_DIRECTORY : 0));
  if (fd < 0) return Status::Error(ErrorCode::kIo, path + ": cannot open to sync: " + std::strerror(errno));
  const bool ok = ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok) return Status::Error(ErrorCode::kIo, path + ": fsync failed: " + std::strerror(err));
  return Status::Ok();
}

}  // namespace

Status save_packing(const std::string& path, const std::string& group, const Packing& p) {
  h5::CallGuard guard;
  std::string g = group;
  if (Status s = prepare_save(path, g, p); !s) return s;
  auto file = h5::open_for_write(path);
  if (!file.ok()) return file.status();
  if (Status s = write_packing(file.value().get(), {path, g}, p); !s) {
    h5::remove_group_quietly(file.value().get(), g);  // leave no partial packing behind
    return s;
  }
  return h5::close_written_file(file.value(), path);
}

Result<Packing> load_packing(const std::string& path, const std::string& group) {
  h5::CallGuard guard;
  auto g = h5::normalize_group(group);
  if (!g.ok()) return Status::Invalid(path + ": " + g.status().message());
  auto file = h5::open_for_read(path);
  if (!file.ok()) return file.status();
  return read_packing(file.value().get(), {path, g.value()});
}

Status save_packing_file_atomic(const std::string& path, const Packing& p, const std::string& group) {
  h5::CallGuard guard;
  std::string g = group;
  if (Status s = prepare_save(path, g, p); !s) return s;
  const std::string tmp = path + ".tmp";
  Status s = [&]() -> Status {
    auto file = h5::create_fresh(tmp);  // truncates a .tmp left by an earlier crash
    if (!file.ok()) return file.status();
    if (Status w = write_packing(file.value().get(), {tmp, g}, p); !w) return w;
    return h5::close_written_file(file.value(), tmp);
  }();
  if (s) s = sync_file(tmp, false);
  if (s) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) s = Status::Error(ErrorCode::kIo, tmp + ": cannot rename to " + path + ": " + ec.message());
  }
  if (!s) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return s;
  }
  // Makes the rename itself durable; the file is complete either way, so failure is not fatal.
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  sync_file(parent.empty() ? std::string(".") : parent.string(), true);
  return Status::Ok();
}

}  // namespace grainfit
