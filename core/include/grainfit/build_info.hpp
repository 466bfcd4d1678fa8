#pragma once
// Which grainfit made an output: the version, the git commit of the checkout it was built from
// ("unknown" when not built from one; "-modified" when the checkout had uncommitted changes at
// configure time), the build type, the compiler and its flags. Recorded in history.h5 (dem) and
// report.json (calibrate) so that a result can be traced to the code that produced it.
#include <string>

#include "grainfit/build_info_generated.hpp"

namespace grainfit {

struct BuildInfo {
  const char* version;     ///< the project version, e.g. "0.1.0"
  const char* commit;      ///< `git rev-parse --short HEAD` at configure time, or "unknown"
  const char* build_type;  ///< CMAKE_BUILD_TYPE, e.g. "Release"
  const char* compiler;    ///< e.g. "GNU 12.2.0"
  const char* flags;       ///< the C++ flags and compile options, e.g. "-Wall ... -O3 -march=native"
};

inline constexpr BuildInfo build_info() {
  return {GRAINFIT_BUILD_VERSION, GRAINFIT_BUILD_COMMIT, GRAINFIT_BUILD_TYPE, GRAINFIT_BUILD_COMPILER,
          GRAINFIT_BUILD_FLAGS};
}

/// The version of the trajectories: bumped by every commit after which the same inputs give
/// different numbers (a changed law, servo, path or default), and not by speed work that keeps
/// them bit-identical (the bench hash). Stored results carry it, and the calibration's evaluation
/// cache keys on it, so that a cache made by older code is not read as today's runs.
///   1: up to session 5 (bench hash 0276e9d2ac7e7fdb at N = 2,000);
///   2: the servo's lateral cap no longer shrinks with the inertia number, and its health is a
///      result (max_confinement_error 10 % of Pc, isochoric check).
inline constexpr int kTrajectoryVersion = 2;

/// The arithmetic of this build's trajectories, for the same keys: the code fuses its products
/// into FMAs where the target has them (the native build here) and not where it has none (the
/// portable build, GRAINFIT_NATIVE=OFF), so the two builds' runs differ in their last bits
/// (bench hash 0276e9d2ac7e7fdb against 6e8b5244ea0d07a7 at N = 2,000) and must not share an
/// evaluation cache. Empty for FMA builds, whose keys stay as they were.
#ifdef __FMA__
inline constexpr const char* kArithmeticTag = "";
#else
inline constexpr const char* kArithmeticTag = ".nofma";
#endif

/// One line for logs and reports: "grainfit 0.1.0 (commit 7090dda, Release, GNU 12.2.0: -O3 ...)".
inline std::string build_info_text() {
  const BuildInfo b = build_info();
  return std::string("grainfit ") + b.version + " (commit " + b.commit + ", " + b.build_type + ", " + b.compiler +
         ": " + b.flags + ")";
}

}  // namespace grainfit
