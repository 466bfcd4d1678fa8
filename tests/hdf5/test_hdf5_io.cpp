// HDF5 packings and tables: exact round trips, groups sharing a file, replacement, errors as
// Status (never printed), and atomic checkpoint files.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "grainfit/hdf5/hdf5_io.hpp"

namespace grainfit {
namespace {

namespace fs = std::filesystem;

// ---- fixtures and helpers -------------------------------------------------------------------

class Hdf5Io : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(GRAINFIT_BINARY_DIR) / "test_hdf5_io_files" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    // Every handle closed on every path, the failing ones included.
    EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
    std::error_code ec;
    if (!HasFailure()) fs::remove_all(dir_, ec);  // keep the files of a failed test to look at
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

 private:
  fs::path dir_;
};

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}
bool same_bytes(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same_bytes(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof(Vec3)) == 0; }

// Values that no decimal text round trip would keep: thirds, a subnormal, −0, extremes.
double awkward(int k) {
  static const double values[] = {1.0 / 3.0, -2.0 / 7.0, 5e-324, -0.0, 1.7976931348623157e308,
                                  0.1 + 0.2, -1e-17, std::nextafter(1.0, 2.0)};
  return values[k % 8] * (1 + k / 8);
}

Packing make_packing() {
  Packing p;
  p.particles.add({0.1, 0.2, 0.3}, 0.011, 2650);
  p.particles.add({0.4, 0.1, 0.2}, 0.0123, 2650);
  p.particles.add({0.25, 0.45, 0.05}, 0.0099, 2500);
  p.particles.add({0.05, 0.05, 0.45}, 0.0101, 2650);
  int k = 0;
  for (std::size_t n = 0; n < p.particles.size(); ++n) {
    p.particles.velocity[n] = {awkward(k++), awkward(k++), awkward(k++)};
    p.particles.angular_velocity[n] = {awkward(k++), -3.5, 1e3 / 7};
    p.particles.force[n] = {awkward(k++), 2.0 / 3.0, -1e-9};
    p.particles.torque[n] = {1e-12 / 3, awkward(k++), 0};
    p.particles.id[n] = static_cast<std::uint32_t>(100 + 7 * n);  // not the index, as after a permute
  }
  p.cell.length = {0.5 + 1.0 / 3e3, 0.5, 0.5 - 1e-7};
  p.cell.reference_length = {0.5, 0.5 + 1e-9, 0.5};
  p.cell.velocity_gradient = {-1e-3 / 3, 5e-4, 5e-4 / 7};

  // Rows sorted by (i, j); two of the five do not touch and are not stored.
  PairTable& c = p.contacts;
  c.resize(5);
  const std::uint32_t rows[5][2] = {{0, 1}, {0, 2}, {1, 2}, {1, 3}, {2, 3}};
  const std::uint8_t flags[5] = {kTouching | kAdhesive, 0, kAdhesive, kTouching, kTouching | kAdhesive};
  for (std::size_t r = 0; r < 5; ++r) {
    c.i[r] = rows[r][0];
    c.j[r] = rows[r][1];
    c.image[r] = {static_cast<std::int8_t>(r % 3) , -1, static_cast<std::int8_t>(1 - r % 2), 0};
    c.flags[r] = flags[r];
    c.shear_force[r] = {awkward(k++), awkward(k++), 1e-3 * r};
    c.rolling_moment[r] = {1e-7 / 3, awkward(k++), -0.0};
    c.twisting_moment[r] = awkward(k++);
  }

  p.model.Ec_Pa = 1.234e8;
  p.model.alpha_s = 0.3;
  p.model.alpha_r = 1.0 / 3.0;
  p.model.eta_r = 0.05;
  p.model.friction_angle_rad = deg_to_rad(23.7);
  p.model.sigmaA_Pa = 5e3 / 3;
  p.model.fragile_adhesion = false;
  p.model.alpha_tw = 0.7;
  p.model.eta_tw = 0.2;

  p.text_attributes = {{"scene_json", R"({"n": 4, "σA_Pa": 5000, "note": "quotes \" and \\ ok"})"},
                       {"grainfit_version", "0.1.0"},
                       {"stage", "after_release"},
                       {"empty", ""}};
  p.number_attributes = {{"n0", 0.3812345678901234}, {"Pc_Pa", 1e5}, {"time_s", 1.0 / 3.0},
                         {"seed", 42}, {"minus_zero", -0.0}, {"nan", std::numeric_limits<double>::quiet_NaN()}};
  return p;
}

void expect_same_particles(const Particles& a, const Particles& b) {
  EXPECT_TRUE(same_bytes(a.position, b.position));
  EXPECT_TRUE(same_bytes(a.velocity, b.velocity));
  EXPECT_TRUE(same_bytes(a.angular_velocity, b.angular_velocity));
  EXPECT_TRUE(same_bytes(a.force, b.force));
  EXPECT_TRUE(same_bytes(a.torque, b.torque));
  EXPECT_TRUE(same_bytes(a.radius, b.radius));
  EXPECT_TRUE(same_bytes(a.mass, b.mass));
  EXPECT_TRUE(same_bytes(a.inv_mass, b.inv_mass));
  EXPECT_TRUE(same_bytes(a.inv_inertia, b.inv_inertia));
  EXPECT_TRUE(same_bytes(a.id, b.id));
}

// The touching rows of `c`, which is what a saved and loaded table must hold.
PairTable touching_rows(const PairTable& c) {
  PairTable t;
  for (std::size_t r = 0; r < c.size(); ++r) {
    if (!(c.flags[r] & kTouching)) continue;
    t.i.push_back(c.i[r]);
    t.j.push_back(c.j[r]);
    t.image.push_back(c.image[r]);
    t.flags.push_back(c.flags[r]);
    t.shear_force.push_back(c.shear_force[r]);
    t.rolling_moment.push_back(c.rolling_moment[r]);
    t.twisting_moment.push_back(c.twisting_moment[r]);
  }
  return t;
}

void expect_same_packing(const Packing& saved, const Packing& loaded) {
  expect_same_particles(saved.particles, loaded.particles);
  EXPECT_TRUE(same_bytes(saved.cell.length, loaded.cell.length));
  EXPECT_TRUE(same_bytes(saved.cell.reference_length, loaded.cell.reference_length));
  EXPECT_TRUE(same_bytes(saved.cell.velocity_gradient, loaded.cell.velocity_gradient));

  const PairTable want = touching_rows(saved.contacts);
  const PairTable& got = loaded.contacts;
  EXPECT_TRUE(same_bytes(want.i, got.i));
  EXPECT_TRUE(same_bytes(want.j, got.j));
  EXPECT_TRUE(same_bytes(want.image, got.image));
  EXPECT_TRUE(same_bytes(want.flags, got.flags));
  EXPECT_TRUE(same_bytes(want.shear_force, got.shear_force));
  EXPECT_TRUE(same_bytes(want.rolling_moment, got.rolling_moment));
  EXPECT_TRUE(same_bytes(want.twisting_moment, got.twisting_moment));
  // Per-step results are not stored; they come back zero and sized for the engine.
  EXPECT_EQ(got.force_on_j.size(), got.size());
  EXPECT_EQ(got.torque.size(), 2 * got.size());

  const ContactModel &m = saved.model, &n = loaded.model;
  EXPECT_TRUE(same_bytes(m.Ec_Pa, n.Ec_Pa));
  EXPECT_TRUE(same_bytes(m.alpha_s, n.alpha_s));
  EXPECT_TRUE(same_bytes(m.alpha_r, n.alpha_r));
  EXPECT_TRUE(same_bytes(m.eta_r, n.eta_r));
  EXPECT_TRUE(same_bytes(m.friction_angle_rad, n.friction_angle_rad));
  EXPECT_TRUE(same_bytes(m.sigmaA_Pa, n.sigmaA_Pa));
  EXPECT_EQ(m.fragile_adhesion, n.fragile_adhesion);
  EXPECT_TRUE(same_bytes(m.alpha_tw, n.alpha_tw));
  EXPECT_TRUE(same_bytes(m.eta_tw, n.eta_tw));

  EXPECT_EQ(saved.text_attributes, loaded.text_attributes);
  ASSERT_EQ(saved.number_attributes.size(), loaded.number_attributes.size());
  for (const auto& [name, value] : saved.number_attributes) {
    ASSERT_TRUE(loaded.number_attributes.count(name)) << name;
    EXPECT_TRUE(same_bytes(value, loaded.number_attributes.at(name))) << name;
  }
}

Packing single_particle() {
  Packing p;
  p.particles.add({0.25, 0.25, 0.25}, 0.01, 2650);
  p.particles.velocity[0] = {1.0 / 3, 0, -0.0};
  p.cell.length = {0.1, 0.1, 0.1};
  return p;
}

// ---- raw HDF5, for damaging files the way a bug or another tool might -----------------------

struct RawFile {
  explicit RawFile(const std::string& path) : id(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)) {}
  ~RawFile() { if (id >= 0) H5Fclose(id); }
  hid_t id;
};

void write_raw(hid_t file, const std::string& path, hid_t type, const void* data, std::vector<hsize_t> dims,
               const char* unit = nullptr) {
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0) H5Ldelete(file, path.c_str(), H5P_DEFAULT);
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(file, path.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0) << path;
  H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  if (unit != nullptr) {
    const hid_t str = H5Tcopy(H5T_C_S1);
    H5Tset_size(str, H5T_VARIABLE);
    const hid_t scalar = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(d, "unit", str, scalar, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, str, &unit);
    H5Aclose(a);
    H5Sclose(scalar);
    H5Tclose(str);
  }
  H5Dclose(d);
  H5Sclose(space);
}

std::string read_unit(const std::string& path, const std::string& dataset) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  const hid_t a = H5Aopen(d, "unit", H5P_DEFAULT);
  const hid_t str = H5Tcopy(H5T_C_S1);
  H5Tset_size(str, H5T_VARIABLE);
  H5Tset_cset(str, H5T_CSET_UTF8);
  char* value = nullptr;
  H5Aread(a, str, &value);
  std::string out = value != nullptr ? value : "";
  H5free_memory(value);
  H5Tclose(str);
  H5Aclose(a);
  H5Dclose(d);
  H5Fclose(f);
  return out;
}

::testing::AssertionResult fails_mentioning(const Status& s, std::initializer_list<std::string> parts) {
  if (s.ok()) return ::testing::AssertionFailure() << "succeeded";
  for (const std::string& part : parts)
    if (s.message().find(part) == std::string::npos)
      return ::testing::AssertionFailure() << "message lacks '" << part << "': " << s.message();
  return ::testing::AssertionSuccess() << s.message();
}

// ---- packings -------------------------------------------------------------------------------

TEST_F(Hdf5Io, PackingRoundTripIsBitwiseExact) {
  const Packing p = make_packing();
  ASSERT_TRUE(save_packing(file("a.h5"), "/packing", p).ok());
  auto loaded = load_packing(file("a.h5"), "/packing");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded.value().contacts.size(), 3u);  // only the touching rows
  expect_same_packing(p, loaded.value());
}

TEST_F(Hdf5Io, SingleParticleWithoutContactsRoundTrips) {
  const Packing p = single_particle();
  ASSERT_TRUE(save_packing(file("one.h5"), "/packing", p).ok());
  auto loaded = load_packing(file("one.h5"));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded.value().particles.size(), 1u);
  EXPECT_EQ(loaded.value().contacts.size(), 0u);
  expect_same_packing(p, loaded.value());
}

TEST_F(Hdf5Io, DatasetsCarryUnitsAndNativeIntegerTypes) {
  ASSERT_TRUE(save_packing(file("u.h5"), "/packing", make_packing()).ok());
  EXPECT_EQ(read_unit(file("u.h5"), "/packing/particles/position"), "m");
  EXPECT_EQ(read_unit(file("u.h5"), "/packing/particles/angular_velocity"), "rad/s");
  EXPECT_EQ(read_unit(file("u.h5"), "/packing/particles/torque"), "N·m");
  EXPECT_EQ(read_unit(file("u.h5"), "/packing/cell/velocity_gradient"), "1/s");
  EXPECT_EQ(read_unit(file("u.h5"), "/packing/contacts/shear_force"), "N");

  const hid_t f = H5Fopen(file("u.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  auto type_is = [f](const char* path, hid_t want) {
    const hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    const hid_t t = H5Dget_type(d);
    const bool same = H5Tequal(t, want) > 0;
    H5Tclose(t);
    H5Dclose(d);
    return same;
  };
  EXPECT_TRUE(type_is("/packing/particles/id", H5T_NATIVE_UINT32));
  EXPECT_TRUE(type_is("/packing/contacts/i", H5T_NATIVE_UINT32));
  EXPECT_TRUE(type_is("/packing/contacts/image", H5T_NATIVE_INT8));
  EXPECT_TRUE(type_is("/packing/contacts/flags", H5T_NATIVE_UINT8));
  EXPECT_TRUE(type_is("/packing/particles/velocity", H5T_NATIVE_DOUBLE));
  const hid_t d = H5Dopen2(f, "/packing/particles/velocity", H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  EXPECT_EQ(H5Sget_simple_extent_ndims(space), 2);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[0], 4u);
  EXPECT_EQ(dims[1], 3u);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
}

TEST_F(Hdf5Io, SeveralGroupsShareOneFile) {
  const std::string h = file("history.h5");
  const Packing a = make_packing();
  Packing b = single_particle();
  b.text_attributes["stage"] = "after_compaction";
  ASSERT_TRUE(save_packing(h, "/packings/after_release", a).ok());
  ASSERT_TRUE(save_packing(h, "packings/after_compaction", b).ok());  // relative to the root
  const Table t{{"step", "q"}, {"1", "Pa"}, {{0, 1, 2}, {0.0, 1.5e3, 2.0 / 3}}};
  ASSERT_TRUE(save_table(h, "/histories/triaxial", t, {{"path", "drained"}}).ok());
  ASSERT_TRUE(save_attributes(h, "/metadata", {{{"scene", "{}"}}, {{"seed", 7}}}).ok());

  auto la = load_packing(h, "/packings/after_release");
  auto lb = load_packing(h, "/packings/after_compaction");
  auto lt = load_table(h, "/histories/triaxial");
  auto lm = load_attributes(h, "/metadata");
  ASSERT_TRUE(la.ok() && lb.ok() && lt.ok() && lm.ok());
  expect_same_packing(a, la.value());
  expect_same_packing(b, lb.value());
  EXPECT_EQ(lt.value().columns, t.columns);
  EXPECT_EQ(lm.value().text.at("scene"), "{}");
  EXPECT_EQ(lm.value().number.at("seed"), 7.0);
}

TEST_F(Hdf5Io, WritingAGroupReplacesItAndLeavesTheOthers) {
  const std::string h = file("r.h5");
  ASSERT_TRUE(save_packing(h, "/packing", make_packing()).ok());
  ASSERT_TRUE(save_packing(h, "/other", make_packing()).ok());
  const Packing one = single_particle();
  ASSERT_TRUE(save_packing(h, "/packing", one).ok());
  auto loaded = load_packing(h, "/packing");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  expect_same_packing(one, loaded.value());  // no attribute or row of the first packing left
  EXPECT_TRUE(load_packing(h, "/other").ok());

  ASSERT_TRUE(save_table(h, "/t", {{"a", "b"}, {"m", "s"}, {{1}, {2}}}, {{"old", "yes"}}).ok());
  ASSERT_TRUE(save_table(h, "/t", {{"c"}, {"N"}, {{3, 4}}}).ok());
  auto t = load_table(h, "/t");
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t.value().names, std::vector<std::string>{"c"});
  EXPECT_TRUE(load_attributes(h, "/t").value().text.empty());
  const hid_t f = H5Fopen(h.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_EQ(H5Lexists(f, "/t/a", H5P_DEFAULT), 0);
  H5Fclose(f);
}

// ---- tables ---------------------------------------------------------------------------------

TEST_F(Hdf5Io, TableRoundTripKeepsOrderNamesUnitsAndBits) {
  Table t;
  t.names = {"time", "eps_a", "q", "M_roll"};  // not alphabetical: order must survive
  t.units = {"s", "1", "Pa", "N·m"};
  t.columns.resize(4);
  for (int k = 0; k < 50; ++k) {
    t.columns[0].push_back(k * 1e-6 / 3);
    t.columns[1].push_back(awkward(k));
    t.columns[2].push_back(std::exp(k / 7.0));
    t.columns[3].push_back(-awkward(k + 3));
  }
  ASSERT_TRUE(save_table(file("t.h5"), "/histories/triaxial", t, {{"stage", "shear"}, {"scene_json", "{}"}}).ok());
  auto loaded = load_table(file("t.h5"), "/histories/triaxial");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded.value().names, t.names);
  EXPECT_EQ(loaded.value().units, t.units);
  ASSERT_EQ(loaded.value().columns.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_TRUE(same_bytes(loaded.value().columns[k], t.columns[k]));
  EXPECT_EQ(read_unit(file("t.h5"), "/histories/triaxial/M_roll"), "N·m");

  auto attrs = load_attributes(file("t.h5"), "/histories/triaxial");
  ASSERT_TRUE(attrs.ok()) << attrs.status().message();
  const std::map<std::string, std::string> want{{"stage", "shear"}, {"scene_json", "{}"}};
  EXPECT_EQ(attrs.value().text, want);  // format markers and `columns` left out
  EXPECT_TRUE(attrs.value().number.empty());
}

TEST_F(Hdf5Io, EmptyTablesRoundTrip) {
  ASSERT_TRUE(save_table(file("e.h5"), "/no_columns", {}).ok());
  ASSERT_TRUE(save_table(file("e.h5"), "/no_rows", {{"x", "y"}, {"m", "m"}, {{}, {}}}).ok());
  auto a = load_table(file("e.h5"), "/no_columns");
  auto b = load_table(file("e.h5"), "/no_rows");
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_TRUE(a.value().names.empty());
  EXPECT_EQ(b.value().names.size(), 2u);
  EXPECT_TRUE(b.value().columns[0].empty() && b.value().columns[1].empty());
}

// ---- errors ---------------------------------------------------------------------------------

TEST_F(Hdf5Io, MissingFileIsAnIoError) {
  auto r = load_packing(file("absent.h5"), "/packing");
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_TRUE(fails_mentioning(r.status(), {file("absent.h5"), "no such file"}));
  EXPECT_TRUE(fails_mentioning(load_table(file("absent.h5"), "/t").status(), {"no such file"}));
}

TEST_F(Hdf5Io, MissingGroupNamesFileAndGroup) {
  ASSERT_TRUE(save_packing(file("g.h5"), "/packing", single_particle()).ok());
  auto r = load_packing(file("g.h5"), "/packings/after_release");
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_TRUE(fails_mentioning(r.status(), {file("g.h5"), "/packings/after_release", "no such group"}));
  EXPECT_TRUE(fails_mentioning(load_table(file("g.h5"), "/histories/x").status(), {"/histories/x", "no such group"}));
}

TEST_F(Hdf5Io, TextFileIsNotHdf5AndIsNotOverwritten) {
  const std::string path = file("notes.h5");
  { std::ofstream(path) << "this is not HDF5\n"; }
  EXPECT_TRUE(fails_mentioning(load_packing(path, "/packing").status(), {path, "not an HDF5 file"}));
  EXPECT_TRUE(fails_mentioning(load_table(path, "/t").status(), {path}));
  EXPECT_TRUE(fails_mentioning(save_packing(path, "/packing", single_particle()), {path, "not an HDF5 file"}));
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), "this is not HDF5\n");
}

TEST_F(Hdf5Io, InconsistentLengthNamesTheDataset) {
  const std::string h = file("bad.h5");
  ASSERT_TRUE(save_packing(h, "/packing", make_packing()).ok());
  {
    RawFile f(h);
    const std::vector<double> three_rows(9, 1.0);
    write_raw(f.id, "/packing/particles/velocity", H5T_NATIVE_DOUBLE, three_rows.data(), {3, 3}, "m/s");
  }
  auto r = load_packing(h, "/packing");
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_TRUE(fails_mentioning(r.status(), {h, "/packing/particles/velocity", "3 rows, expected 4"}));
}

TEST_F(Hdf5Io, MalformedDatasetsAreRejected) {
  const std::string h = file("bad.h5");
  auto damage_then_load = [&](auto damage) {
    EXPECT_TRUE(save_packing(h, "/packing", make_packing()).ok());
    {
      RawFile f(h);
      damage(f.id);
    }
    return load_packing(h, "/packing").status();
  };
  EXPECT_TRUE(fails_mentioning(damage_then_load([](hid_t f) { H5Ldelete(f, "/packing/particles/mass", H5P_DEFAULT); }),
                               {"/packing/particles/mass", "no such dataset"}));
  EXPECT_TRUE(fails_mentioning(damage_then_load([](hid_t f) {
                                 const std::vector<double> v(8, 0.1);
                                 write_raw(f, "/packing/particles/position", H5T_NATIVE_DOUBLE, v.data(), {4, 2});
                               }),
                               {"/packing/particles/position", "expected 3 columns"}));
  EXPECT_TRUE(fails_mentioning(damage_then_load([](hid_t f) {
                                 const std::vector<double> v(4, 0.01);
                                 write_raw(f, "/packing/particles/radius", H5T_NATIVE_DOUBLE, v.data(), {4}, "mm");
                               }),
                               {"/packing/particles/radius", "unit is 'mm'"}));
  EXPECT_TRUE(fails_mentioning(damage_then_load([](hid_t f) {
                                 const std::vector<std::uint32_t> j{5, 5, 5};  // 4 particles
                                 write_raw(f, "/packing/contacts/j", H5T_NATIVE_UINT32, j.data(), {3});
                               }),
                               {h, "/packing", "contacts row 0", "particle count"}));
  EXPECT_TRUE(fails_mentioning(damage_then_load([](hid_t f) {
                                 const std::vector<std::uint8_t> flags{kTouching, 0, kTouching};
                                 write_raw(f, "/packing/contacts/flags", H5T_NATIVE_UINT8, flags.data(), {3});
                               }),
                               {"contacts row 1", "kTouching"}));
  EXPECT_TRUE(fails_mentioning(damage_then_load([](hid_t f) { H5Adelete_by_name(f, "/packing/model", "eta_r", H5P_DEFAULT); }),
                               {"/packing/model", "eta_r"}));
  EXPECT_TRUE(fails_mentioning(damage_then_load([](hid_t f) { H5Adelete_by_name(f, "/packing", "format", H5P_DEFAULT); }),
                               {"/packing", "not a grainfit.packing group"}));
}

TEST_F(Hdf5Io, MalformedTableNamesTheColumn) {
  const std::string h = file("t.h5");
  ASSERT_TRUE(save_table(h, "/t", {{"a", "b"}, {"s", "m"}, {{1, 2, 3}, {4, 5, 6}}}).ok());
  {
    RawFile f(h);
    const double two[2] = {1, 2};
    write_raw(f.id, "/t/b", H5T_NATIVE_DOUBLE, two, {2}, "m");
  }
  EXPECT_TRUE(fails_mentioning(load_table(h, "/t").status(), {h, "/t/b", "2 rows, expected 3"}));
}

TEST_F(Hdf5Io, LoadingTheWrongKindOfGroupFails) {
  const std::string h = file("k.h5");
  ASSERT_TRUE(save_packing(h, "/packing", single_particle()).ok());
  ASSERT_TRUE(save_table(h, "/t", {{"a"}, {"s"}, {{1}}}).ok());
  EXPECT_TRUE(fails_mentioning(load_table(h, "/packing").status(), {"is a 'grainfit.packing' group"}));
  EXPECT_TRUE(fails_mentioning(load_packing(h, "/t").status(), {"is a 'grainfit.table' group"}));
}

TEST_F(Hdf5Io, InvalidInputIsRejectedBeforeTheFileIsTouched) {
  const std::string h = file("v.h5");
  Packing bad = make_packing();
  bad.particles.velocity.pop_back();
  Status s = save_packing(h, "/packing", bad);
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(fails_mentioning(s, {"particles/velocity"}));
  EXPECT_FALSE(fs::exists(h));

  // A good packing stays when a bad one is written over it.
  const Packing good = make_packing();
  ASSERT_TRUE(save_packing(h, "/packing", good).ok());
  Packing unsorted = make_packing();
  unsorted.contacts.i[4] = 0;  // touching row 4 becomes (0, 3), after touching row 3 (1, 3)
  EXPECT_TRUE(fails_mentioning(save_packing(h, "/packing", unsorted), {"sorted"}));
  Packing self_pair = make_packing();
  self_pair.contacts.j[0] = self_pair.contacts.i[0];
  EXPECT_TRUE(fails_mentioning(save_packing(h, "/packing", self_pair), {"i < j"}));
  Packing reserved = make_packing();
  reserved.text_attributes["format"] = "mine";
  EXPECT_TRUE(fails_mentioning(save_packing(h, "/packing", reserved), {"reserved"}));
  Packing both = make_packing();
  both.text_attributes["n0"] = "0.4";
  EXPECT_TRUE(fails_mentioning(save_packing(h, "/packing", both), {"both text and number"}));
  EXPECT_TRUE(fails_mentioning(save_packing(h, "/", good), {"below the root"}));
  auto still = load_packing(h, "/packing");
  ASSERT_TRUE(still.ok()) << still.status().message();
  expect_same_packing(good, still.value());

  EXPECT_TRUE(fails_mentioning(save_table(h, "/t", {{"a", "a"}, {"s", "s"}, {{1}, {2}}}), {"appears twice"}));
  EXPECT_TRUE(fails_mentioning(save_table(h, "/t", {{"a", "b"}, {"s", "s"}, {{1}, {2, 3}}}), {"column 'b'"}));
  EXPECT_TRUE(fails_mentioning(save_table(h, "/t", {{"a/b"}, {"s"}, {{1}}}), {"'/'"}));
  EXPECT_TRUE(fails_mentioning(save_table(h, "/t", {{"a"}, {}, {{1}}}), {"1 names, 0 units"}));
}

TEST_F(Hdf5Io, Hdf5PrintsNothingAndTheCallersHandlerIsRestored) {
  H5E_auto2_t before_func = nullptr;
  void* before_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &before_func, &before_data);
  ASSERT_NE(before_func, nullptr);  // HDF5's default printer is on in this process

  const std::string text = file("text.h5");
  { std::ofstream(text) << "plain text\n"; }
  ASSERT_TRUE(save_packing(file("p.h5"), "/packing", single_particle()).ok());
  ::testing::internal::CaptureStderr();
  EXPECT_FALSE(load_packing(text, "/packing").ok());
  EXPECT_FALSE(load_packing(file("p.h5"), "/absent").ok());
  EXPECT_FALSE(load_table(file("p.h5"), "/packing").ok());
  EXPECT_FALSE(save_packing(text, "/packing", single_particle()).ok());
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");

  H5E_auto2_t after_func = nullptr;
  void* after_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &after_func, &after_data);
  EXPECT_EQ(after_func, before_func);
  EXPECT_EQ(after_data, before_data);
}

// ---- atomic checkpoints ---------------------------------------------------------------------

TEST_F(Hdf5Io, AtomicSaveLeavesNoTmpAndReplacesTheFile) {
  const std::string path = file("checkpoint.h5");
  const Packing first = make_packing();
  ASSERT_TRUE(save_packing_file_atomic(path, first).ok());
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  auto a = load_packing(path);
  ASSERT_TRUE(a.ok()) << a.status().message();
  expect_same_packing(first, a.value());

  { std::ofstream(path + ".tmp") << "left by a crash"; }
  const Packing second = single_particle();
  ASSERT_TRUE(save_packing_file_atomic(path, second, "/packings/final").ok());
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  auto b = load_packing(path, "/packings/final");
  ASSERT_TRUE(b.ok()) << b.status().message();
  expect_same_packing(second, b.value());
  // A fresh file: the earlier packing is gone, not merged.
  EXPECT_TRUE(fails_mentioning(load_packing(path).status(), {"no such group"}));
}

TEST_F(Hdf5Io, FailedAtomicSaveRemovesTheTmpAndKeepsThePath) {
  const std::string path = file("is_a_directory");
  fs::create_directories(fs::path(path) / "inside");  // rename onto a non-empty directory fails
  const Status s = save_packing_file_atomic(path, single_particle());
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_TRUE(fails_mentioning(s, {"rename"}));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_TRUE(fs::is_directory(fs::path(path) / "inside"));

  Packing bad = single_particle();
  bad.particles.radius[0] = -1;
  EXPECT_EQ(save_packing_file_atomic(file("c.h5"), bad).code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(file("c.h5")));
  EXPECT_FALSE(fs::exists(file("c.h5.tmp")));
}

}  // namespace
}  // namespace grainfit
