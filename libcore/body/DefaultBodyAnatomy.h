#pragma once
/// @file DefaultBodyAnatomy.h
/// @brief Internal to the default body generator (DefaultBody.cpp): the parametric
/// anatomy (24 joints plus "limbs", generalised cylinders with elliptic cross-sections
/// and ellipsoidal end caps), its implicit surface, and the analytic map that carries a
/// point from the mean anatomy to the anatomy of other shape parameters.
///
/// A limb has an origin a, an orthonormal frame (u1, u2, e), a length L along e and
/// stations t_k in [0, 1] (t_0 = 0, t_last = 1) with half-axes r1, r2 along u1, u2 and an
/// offset (o1, o2) of the cross-section centre, interpolated by monotone cubic Hermite
/// splines (zero end slopes). In local coordinates q = [u1 u2 e]^T (p - a), t = q_e / L,
///   X = (q_1 - o1(t)) / r1(t),  Y = (q_2 - o2(t)) / r2(t),
///   E = (q_e / c0)^2 for t < 0, ((q_e - L) / c1)^2 for t > 1, else 0   (caps c0, c1)
///   F = sqrt(X^2 + Y^2 + E) - 1   (negative inside),   d = F / |grad F|  (distance estimate)
/// The body is min over blend pairs (i, j) of smin_k(d_i, d_j) (quadratic smooth minimum):
/// only anatomically adjacent limbs blend, so the two thighs never fuse at the crotch.

#include <Eigen/Core>
#include <array>
#include <vector>

#include "body/Kinematics.h"
#include "body/Skeleton.h"

namespace simulcap::default_body {

/// @brief Number of shape parameters of the default body.
inline constexpr int kShapeCount = 10;

struct Station {
  double t = 0, r1 = 0, r2 = 0, o1 = 0, o2 = 0;
};

struct Limb {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();     ///< a
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();  ///< columns u1, u2, e
  double length = 1.0;
  double cap0 = 0.01, cap1 = 0.01;
  std::vector<Station> stations;
  std::vector<Station> slopes;  ///< d/dt of r1, r2, o1, o2 at the stations (finalize())
  BodyPart part = BodyPart::kTorso;
  Eigen::Vector3d boxMin, boxMax;  ///< bounds of the limb itself (finalize())

  /// @brief Computes the spline slopes and the bounds; call after filling the stations.
  void finalize();
  /// @brief Profile (r1, r2, o1, o2 in the Station fields) and its t-derivative at @p t
  /// (clamped to [0, 1]; the derivative is zero outside).
  void profile(double t, Station& value, Station& derivative) const;
  /// @brief Distance estimate d = F / |grad F| at @p p; the gradient of F (unnormalised)
  /// goes to @p gradient when non-null.
  double distance(const Eigen::Vector3d& p) const;
};

struct BlendPair {
  int a, b;
  double k;  ///< blend radius (metres)
};

/// @brief Joints, limbs and blends at one shape; the structure (number and order of
/// limbs and stations) is the same for every shape.
struct Anatomy {
  JointPositions joints;
  std::vector<Limb> limbs;
  std::vector<BlendPair> blends;
  double margin = 0.05;  ///< limb bounds are expanded by this for culling
};

/// @brief The anatomy at shape coefficients @p beta (kShapeCount entries, one population
/// standard deviation per unit; empty = mean).
Anatomy buildAnatomy(const Eigen::VectorXd& beta);

/// @brief The body's implicit function (distance estimate, negative inside) at @p p;
/// @p owner (if non-null) receives the limb with the smallest distance estimate.
double bodyDistance(const Anatomy& anatomy, const Eigen::Vector3d& p, int* owner = nullptr);

/// @brief Numerical gradient of bodyDistance (central differences, step @p h).
Eigen::Vector3d bodyGradient(const Anatomy& anatomy, const Eigen::Vector3d& p, double h = 1e-4);

/// @brief Carries @p p, expressed relative to limb @p limb of @p from, to the same limb of
/// @p to: position along the axis by station intervals, cross-section coordinates (X, Y)
/// and cap coordinates kept, so a point on the surface of the limb stays on it.
Eigen::Vector3d mapPoint(const Limb& from, const Limb& to, const Eigen::Vector3d& p);

}  // namespace simulcap::default_body
