// Fuzzes the Sand Triaxial Test Database reader: load_stdb (sections, quoted CSV, FILE_INFO,
// SOURCES, INDEX_PROPERTIES, PSD, TEST_PROGRAMME, TEST_DATA counts), then load_stdb_test on the
// first tests of the programme and on an unknown id, and the material's accessors.
#include <cmath>
#include <cstdlib>

#include "fuzz_util.hpp"
#include "grainfit/calibrate/curves.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace grainfit::calibrate;
  const std::string path = grainfit::fuzz::write_file("material.csv", grainfit::fuzz::as_text(data, size));
  (void)is_stdb_file(path);
  auto material = load_stdb(path);
  grainfit::fuzz::explain("load_stdb", material.status().message());
  if (!material.ok()) {
    if (material.status().message().empty()) std::abort();
    return 0;
  }
  const StdbMaterial& m = material.value();
  for (std::size_t k = 1; k < m.psd.size(); ++k)
    if (!(m.psd[k].diameter_mm > m.psd[k - 1].diameter_mm)) std::abort();
  (void)m.index("d50");
  (void)m.tests_with_data();
  std::size_t tried = 0;
  for (const StdbTest& t : m.tests) {
    if (tried++ == 4) break;
    (void)m.citation(t);
    auto curve = load_stdb_test(path, t.id);
    grainfit::fuzz::explain(t.id.c_str(), curve.status().message());
    if (!curve.ok()) {
      if (curve.status().message().empty()) std::abort();
      continue;
    }
    const Curve& c = curve.value();
    if (c.size() < 3 || c.q_kPa.size() != c.size() || c.p_kPa.size() != c.size() ||
        (!c.eps_v_pct.empty() && c.eps_v_pct.size() != c.size()) || !(c.Pc_kPa > 0))
      std::abort();
    for (std::size_t i = 1; i < c.size(); ++i)
      if (!(c.eps_a_pct[i] > c.eps_a_pct[i - 1])) std::abort();
  }
  auto unknown = load_stdb_test(path, "no-such-test");
  if (unknown.ok() && !m.find_test("no-such-test")) std::abort();
  (void)load_curve(path, m.tests.empty() ? std::string() : m.tests.front().id);
  return 0;
}
