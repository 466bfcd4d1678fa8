#pragma once
// Stress and strain control of the periodic cell: one controller, a mode per axis. A
// strain-rate axis follows its prescribed velocity gradient; a stress axis gets the velocity
// gradient that would cancel a fraction of its stress error in one step, from the current
// stiffness estimate dσ/dε of the contact network, limited to a maximum rate.
#include <array>

#include "grainfit/simulation.hpp"

namespace grainfit {

enum class AxisControl { kStrainRate, kStress };

struct AxisTarget {
  AxisControl control = AxisControl::kStress;
  /// Stress target (Pa, compression positive) or velocity gradient (1/s, extension positive).
  double value = 0;
};

struct ServoOptions {
  /// Fraction of the stress error corrected per step (stiffness-based); small values are
  /// smooth, large ones react fast but overshoot through the packing's inertia.
  double gain = 0.02;
  /// 1/s, largest |velocity gradient| a stress axis may get.
  double max_strain_rate = 1.0;
  /// Fraction of the change towards the new rate applied per step (low-pass, 1 = none).
  double smoothing = 0.1;
};

class CellServo {
 public:
  CellServo() = default;
  CellServo(std::array<AxisTarget, 3> axes, ServoOptions options) : axes_(axes), options_(options) {}

  /// Sets the simulation's velocity gradient for the next step from its last measured stress.
  void apply(Simulation& sim);

  std::array<AxisTarget, 3>& axes() { return axes_; }
  const std::array<AxisTarget, 3>& axes() const { return axes_; }
  ServoOptions& options() { return options_; }
  /// Largest relative stress error over the stress-controlled axes in the last apply().
  double stress_error() const { return stress_error_; }

 private:
  std::array<AxisTarget, 3> axes_{};
  ServoOptions options_{};
  double stress_error_ = 0;
};

}  // namespace grainfit
