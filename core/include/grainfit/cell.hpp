#pragma once
// Orthorhombic periodic cell. Triaxial paths need principal strains only, so the cell is a box
// with three lengths and a diagonal velocity gradient; no shear of the cell, no general matrix.
#include <cmath>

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
  /// Brings a point into [0, L). A point already inside (0 < x/L < 1 on every axis) comes back
  /// unchanged without the general case's call: there x − L·floor(x/L) is x, bit for bit. (A
  /// zero goes the general way, which turns −0 into +0.)
  Vec3 wrap(const Vec3& p) const {
    const double qx = p.x / length.x, qy = p.y / length.y, qz = p.z / length.z;
    if (qx > 0 && qx < 1 && qy > 0 && qy < 1 && qz > 0 && qz < 1) return p;
    return wrap_outside(p);
  }
  /// wrap() for a point that may lie outside [0, L).
  Vec3 wrap_outside(const Vec3& p) const;
  /// Shortest periodic image of a separation vector, d − L·shift, with shift = nearbyint(d/L)
  /// per axis also returned (for two centres inside the cell it is −1, 0 or 1, and L·shift is
  /// exact, so the result has the same bits fused or not).
  Vec3 minimum_image(const Vec3& d, Vec3& shift) const {
    Vec3 m;
    for (int k = 0; k < 3; ++k) {
      shift[k] = std::nearbyint(d[k] / length[k]);
      m[k] = d[k] - length[k] * shift[k];
    }
    return m;
  }
  Vec3 minimum_image(const Vec3& d) const {
    Vec3 shift;
    return minimum_image(d, shift);
  }
  /// Sets the strain origin to the current lengths.
  void reset_strain() { reference_length = length; }
};

}  // namespace grainfit
