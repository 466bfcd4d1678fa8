// Strain measures: the log <-> engineering conversion, and how each loader says which measure its
// curve holds (grainfit CSV '# strain:' metadata, STDB engineering) and what radial stress it
// measured (sigma3_kPa column, STDB sigma_r).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "grainfit/calibrate/curves.hpp"
#include "grainfit/calibrate/strain_measure.hpp"

namespace grainfit::calibrate {
namespace {

namespace fs = std::filesystem;

const std::string kDataDir = std::string(GRAINFIT_SOURCE_DIR) + "/data";
const std::string kKarlsruheLoose = kDataDir + "/karlsruhe/karlsruhe_fine_sand_loose_TMD1-5.csv";
const std::string kKarlsruheMedium = kDataDir + "/karlsruhe/karlsruhe_fine_sand_medium_TMD6-15.csv";

// --- conversion -------------------------------------------------------------------------------

TEST(StrainMeasure, TwentyPercentExample) {
  // eps_log = -ln(1 - 0.2) = 0.22314: the 2.3 % the issue quotes at the end of a lab test.
  EXPECT_NEAR(log_from_measure_pct(20.0, StrainMeasure::kEngineering), 22.314355131, 1e-8);
  EXPECT_NEAR(to_measure_pct(22.314355131420976, StrainMeasure::kEngineering), 20.0, 1e-12);
}

TEST(StrainMeasure, LogIsTheIdentity) {
  for (double e : {-12.5, 0.0, 3.0, 150.0}) {
    EXPECT_EQ(to_measure_pct(e, StrainMeasure::kLog), e);
    EXPECT_EQ(log_from_measure_pct(e, StrainMeasure::kLog), e);
  }
}

TEST(StrainMeasure, RoundTrip) {
  for (double log_pct : {-40.0, -5.0, -1e-3, 0.0, 1e-6, 0.1, 2.0, 15.0, 30.0, 69.3, 200.0}) {
    const double eng = to_measure_pct(log_pct, StrainMeasure::kEngineering);
    EXPECT_NEAR(log_from_measure_pct(eng, StrainMeasure::kEngineering), log_pct, 1e-12 * (1 + std::abs(log_pct)))
        << log_pct;
  }
  for (double eng_pct : {-50.0, -3.0, 0.0, 1e-7, 0.5, 20.0, 99.0}) {
    const double lg = log_from_measure_pct(eng_pct, StrainMeasure::kEngineering);
    EXPECT_NEAR(to_measure_pct(lg, StrainMeasure::kEngineering), eng_pct, 1e-12 * (1 + std::abs(eng_pct)))
        << eng_pct;
  }
}

TEST(StrainMeasure, SmallStrainLimit) {
  // -ln(1 - x) = x + x^2/2 + x^3/3 + ..., in %: the measures agree to first order, and the
  // conversion keeps full relative precision (expm1/log1p) where they nearly coincide.
  for (double e : {1e-9, 1e-6, 1e-3, 0.1}) {
    const double lg = log_from_measure_pct(e, StrainMeasure::kEngineering);
    const double series = e + e * e / 200.0 + e * e * e / 30000.0;
    EXPECT_NEAR(lg, series, 1e-15 * e + e * e * e * e / 1e6) << e;
    EXPECT_NEAR(to_measure_pct(lg, StrainMeasure::kEngineering), e, 1e-15 * e) << e;
    EXPECT_GT(lg, e);  // compression: the log strain is the larger
  }
  EXPECT_EQ(log_from_measure_pct(0.0, StrainMeasure::kEngineering), 0.0);
  EXPECT_EQ(to_measure_pct(0.0, StrainMeasure::kEngineering), 0.0);
}

TEST(StrainMeasure, DilationIsNegativeAndConvertsToo) {
  // V/V0 = 1.1 (10 % dilation): eps_v,eng = -10 %, eps_v,log = -ln(1.1) = -9.531 %.
  EXPECT_NEAR(log_from_measure_pct(-10.0, StrainMeasure::kEngineering), -100.0 * std::log(1.1), 1e-12);
  EXPECT_NEAR(to_measure_pct(-100.0 * std::log(1.1), StrainMeasure::kEngineering), -10.0, 1e-12);
  // In dilation the log strain is the smaller in magnitude.
  EXPECT_LT(std::abs(log_from_measure_pct(-10.0, StrainMeasure::kEngineering)), 10.0);
}

TEST(StrainMeasure, NoLogStrainAtOrBeyondFullCompression) {
  EXPECT_TRUE(std::isnan(log_from_measure_pct(100.0, StrainMeasure::kEngineering)));
  EXPECT_TRUE(std::isnan(log_from_measure_pct(120.0, StrainMeasure::kEngineering)));
  EXPECT_TRUE(std::isnan(log_from_measure_pct(std::nan(""), StrainMeasure::kEngineering)));
  EXPECT_TRUE(std::isnan(to_measure_pct(std::nan(""), StrainMeasure::kEngineering)));
  // A huge log strain tends to 100 % engineering and never reaches it.
  EXPECT_LT(to_measure_pct(2000.0, StrainMeasure::kEngineering), 100.0);
}

TEST(StrainMeasure, Names) {
  EXPECT_EQ(measure_name(StrainMeasure::kLog), "log");
  EXPECT_EQ(measure_name(StrainMeasure::kEngineering), "engineering");
}

// --- loaders ----------------------------------------------------------------------------------

class StrainFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("grainfit_strain_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& text) {
    const fs::path p = dir_ / "curve.csv";
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  static std::string csv(const std::string& extra_metadata) {
    return "# Pc_kPa: 100\n" + extra_metadata + "eps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,10,0.05\n0.2,18,0.09\n";
  }
  fs::path dir_;
};

TEST_F(StrainFiles, NoStrainKeyMeansEngineering) {
  auto r = load_curve_csv(write(csv("")));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().strain_measure, StrainMeasure::kEngineering);
  EXPECT_TRUE(r.value().sigma3_kPa.empty());
}

TEST_F(StrainFiles, StrainKeyWithRemark) {
  auto r = load_curve_csv(write(
      csv("# strain: log (axial and volumetric strains are logarithmic: eps_a = -ln(H/H0), eps_v = -ln(V/V0))\n")));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().strain_measure, StrainMeasure::kLog);
  EXPECT_TRUE(r.value().metadata.at("strain").starts_with("log (axial"));
}

TEST_F(StrainFiles, StrainWordsAreCaseInsensitive) {
  for (const auto& [text, measure] : {std::pair{"LOG", StrainMeasure::kLog},
                                      std::pair{"Log(eps = -ln(H/H0))", StrainMeasure::kLog},
                                      std::pair{"engineering", StrainMeasure::kEngineering},
                                      std::pair{"Engineering (dH/H0)", StrainMeasure::kEngineering},
                                      std::pair{"conventional", StrainMeasure::kEngineering}}) {
    auto r = load_curve_csv(write(csv(std::string("# strain: ") + text + "\n")));
    ASSERT_TRUE(r.ok()) << text << ": " << r.status().message();
    EXPECT_EQ(r.value().strain_measure, measure) << text;
  }
}

TEST_F(StrainFiles, UnknownStrainWordNamesFileLineValueAndAllowedWords) {
  const std::string path = write(csv("# test: drained\n# strain: true (Hencky)\n"));
  auto r = load_curve_csv(path);
  ASSERT_FALSE(r.ok());
  const std::string m = r.status().message();
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("line 3: metadata 'strain' = 'true' is not a strain measure; allowed: log"), std::string::npos)
      << m;
  EXPECT_NE(m.find("engineering or conventional"), std::string::npos) << m;
  // An empty value is refused too.
  auto empty = load_curve_csv(write(csv("# strain:\n")));
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("metadata 'strain' = '' is not a strain measure"), std::string::npos)
      << empty.status().message();
}

TEST_F(StrainFiles, DuplicateStrainKey) {
  auto r = load_curve_csv(write(csv("# strain: log\n# strain: log\n")));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("line 3: metadata key 'strain' appears again (first on line 2)"),
            std::string::npos)
      << r.status().message();
}

TEST_F(StrainFiles, Sigma3Column) {
  auto r = load_curve_csv(write("# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,sigma3_kPa\n0,0,0,100\n0.1,10,0.05,99.5\n"
                                "0.2,18,0.09,100.25\n"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().sigma3_kPa, (std::vector<double>{100, 99.5, 100.25}));
}

TEST_F(StrainFiles, Sigma3MustBeAPositivePressure) {
  for (const char* bad : {"0", "-5", "2e9"}) {
    auto r = load_curve_csv(write(std::string("# Pc_kPa: 100\nsigma3_kPa,eps_a_pct,q_kPa,eps_v_pct\n100,0,0,0\n") +
                                  bad + ",0.1,10,0.05\n100,0.2,18,0.09\n"));
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.status().message().find(std::string("line 4, column 1 (sigma3_kPa): '") + bad +
                                        "' is out of range; allowed: > 0 and <= 1e9"),
              std::string::npos)
        << r.status().message();
  }
  auto nan = load_curve_csv(write("# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,sigma3_kPa\n0,0,0,100\n0.1,10,0.05,nan\n"
                                  "0.2,18,0.09,100\n"));
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("'nan' is not a finite number"), std::string::npos);
}

TEST_F(StrainFiles, UnknownColumnMessageListsSigma3) {
  auto r = load_curve_csv(write("# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,sigma_3\n0,0,0,1\n0.1,1,0.1,1\n0.2,2,0.2,1\n"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sigma3_kPa (measured radial stress, kPa; optional)"), std::string::npos)
      << r.status().message();
}

// The shipped YADE twins say '# strain: log'; the laboratory files give none and stay engineering.
TEST(StrainData, TableTwoTwinIsLog) {
  for (const char* name : {"drained_100kPa", "drained_200kPa", "drained_200kPa_seed2", "drained_400kPa",
                           "undrained_200kPa", "drained_100kPa_dense", "drained_200kPa_dense", "drained_400kPa_dense"}) {
    auto r = load_curve_csv(kDataDir + "/table2-twin/" + name + ".csv");
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r.value().strain_measure, StrainMeasure::kLog) << name;
  }
}

TEST(StrainData, KarlsruheIsEngineeringWithMeasuredSigma3) {
  auto r = load_stdb_test(kKarlsruheLoose, "TMD3");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Curve& c = r.value();
  EXPECT_EQ(c.strain_measure, StrainMeasure::kEngineering);
  ASSERT_EQ(c.sigma3_kPa.size(), c.size());
  // First row "TMD3,0,0,200.98,203.48" and last "TMD3,20,1.4532,199.89,710.62".
  EXPECT_DOUBLE_EQ(c.sigma3_kPa.front(), 200.98);
  EXPECT_DOUBLE_EQ(c.sigma3_kPa.back(), 199.89);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_GT(c.sigma3_kPa[i], 0.0);
    EXPECT_NEAR(c.sigma3_kPa[i], c.Pc_kPa, 0.05 * c.Pc_kPa) << "point " << i;
    // q = sigma_v - sigma_r and p = (sigma_v + 2 sigma_r) / 3 come from the same sigma_r.
    EXPECT_NEAR(3.0 * c.p_kPa[i], c.q_kPa[i] + 3.0 * c.sigma3_kPa[i], 1e-9 * c.p_kPa[i]);
  }
}

TEST(StrainData, KarlsruheMediumLoads) {
  auto r = load_stdb_test(kKarlsruheMedium, "TMD8");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().strain_measure, StrainMeasure::kEngineering);
  EXPECT_EQ(r.value().sigma3_kPa.size(), r.value().size());
}

}  // namespace
}  // namespace grainfit::calibrate
