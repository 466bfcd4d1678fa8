#pragma once
// Orthorhombic periodic cell. Triaxial paths need principal strains only, so the cell is a box
// with three lengths and a diagonal velocity gradient; no shear of the cell, no general matrix.
#include "grainfit/vec3.hpp"

namespace grainfit {

struct PeriodicCell {
  Vec3 length{1, 1, 1};            ///< m, current edge lengths
  Vec3 reference_length{1, 1, 1};  ///< m, lengths at which the strain is zero
  /// 1/s, diagonal velocity gradient D = (dL/dt)/L, continuum signs (extension positive).
  Vec3 velocity_gradient{0, 0, 0};

  double volume() const { return length.x * length.y * length.z; }
  /// Log strain, soil mechanics signs (compression positive): ε_k = −ln(L_k / L0_k).
  Vec3 log_strain() const;
  /// Volumetric log strain, contraction positive.
  double volumetric_strain() const;
  /// Advances the lengths by one step: L ← L·exp(D·dt), which keeps Σ ln L exact, so an
  /// isochoric path (ΣD = 0) keeps its volume to round-off.
  void deform(double dt);
  /// Per-axis factor exp(D·dt) that carries positions affinely with the cell in one step.
  Vec3 affine_factor(double dt) const;
  /// Brings a point into [0, L).
  Vec3 wrap(const Vec3& p) const;
  /// Shortest periodic image of a separation vector.
  Vec3 minimum_image(const Vec3& d) const;
  /// Sets the strain origin to the current lengths.
  void reset_strain() { reference_length = length; }
};

}  // namespace grainfit
