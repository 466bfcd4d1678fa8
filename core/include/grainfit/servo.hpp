#pragma once
// Stress and strain control of the periodic cell: one controller, a mode per axis. A
// strain-rate axis follows its prescribed velocity gradient; a stress axis gets the velocity
// gradient that would cancel a fraction of its stress error in one step, from the current
// stiffness estimate dσ/dε of the contact network (PI control), limited to a maximum rate.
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
  /// Proportional gain: fraction of the stress error the strain of one step would cancel,
  /// through the stiffness estimate. Small values are smooth, large ones overshoot through the
  /// packing's inertia.
  double gain = 0.02;
  /// Integral gain (same units per step): removes the steady error a path with a steady
  /// lateral strain rate (drained shear) would otherwise keep.
  double integral_gain = 0.002;
  /// 1/s, largest |velocity gradient| a stress axis may get.
  double max_strain_rate = 1.0;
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
  /// Starts a stress axis' integral part at `rate` (1/s, extension positive): the rate its target
  /// is expected to need, so that the PI control does not first have to build it from an error.
  void preset_rate(int axis, double rate) { integral_[axis] = rate; }
  /// Largest relative stress error over the stress-controlled axes in the last apply().
  double stress_error() const { return stress_error_; }

 private:
  std::array<AxisTarget, 3> axes_{};
  ServoOptions options_{};
  double stress_error_ = 0;
  Vec3 integral_{};  // 1/s, integral part of each stress axis' rate
};

}  // namespace grainfit
