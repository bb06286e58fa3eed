#pragma once
/// @file ClothParams.h
/// @brief The constants of the paper's mass-spring cloth (Sec. 4.2.1 and 5), read from the
/// "cloth" section of the config (configs/default.jsonc cites each one).

#include <string>

namespace simulcap {

class Config;

/// @brief How the paper's "velocity damping coefficient ... 0.1" (Sec. 5) is read; the
/// paper does not give the form.
enum class DampingMode {
  /// A damping force F = -c v (N s/m) in the force sum. It is applied per unit of areal
  /// mass: vertex i gets c_i = c m_i / m_ref (m_ref = vertex_mass_kg), which is exactly
  /// F = -c v on a mesh at the reference edge length and the same cloth on finer meshes.
  /// Velocity decays by (1 - c dt / m_ref) per step (rate c / m_ref = 100 / s by default).
  kForce,
  /// v *= 1 - c dt after every step (rate c per second).
  kLinear,
  /// v *= 1 - c after every step.
  kPerStep,
};

/// @brief Time integration scheme ("cloth.integrator").
enum class ClothIntegrator {
  /// Explicit symplectic Euler, v += a dt then x += v dt (Sec. 4.2.1; the paper's
  /// "explicit Euler", in the order that is stable at its constants).
  kSymplecticEuler,
  /// XPBD (Macklin et al. 2016) with small substeps (Macklin et al. 2019) on the same
  /// stretch and dihedral constraints, a second, independent scheme for ground truth
  /// (ClothXpbd.h; xpbdSubsteps, xpbdIterations).
  kXpbd,
};

/// @brief Config spelling of a damping mode ("force", "linear", "per_step").
const char* dampingModeName(DampingMode mode);
/// @brief Config spelling of an integrator ("symplectic_euler", "xpbd").
const char* integratorName(ClothIntegrator integrator);

struct ClothParams {
  std::string material = "middle";  ///< the name that picked stretchK and torsionW
  float stretchK = 800.0f;          ///< k of F_s = k dx (N/m), per spring (Sec. 5)
  float torsionW = 0.05f;           ///< w of M = w d_alpha (N m/rad), per hinge (Sec. 5)
  float dt = 0.00033f;              ///< time step, s (Sec. 5)
  int stepsPerFrame = 100;          ///< steps between two 30 fps frames (Sec. 5)
  float vertexMassKg = 0.001f;      ///< m_ref: vertex mass at the reference edge (Sec. 5)
  float referenceEdgeM = 0.02f;     ///< edge length at which a vertex weighs m_ref
  DampingMode dampingMode = DampingMode::kForce;
  float damping = 0.1f;   ///< c; its unit depends on dampingMode
  float gravity = 9.81f;  ///< m/s^2; the direction is given to the solver
  /// gamma: a torsion spring's lever arms are never shorter than gamma times their rest
  /// heights (a numerical guard, ClothForces.h; 0 = the exact gradient everywhere).
  float torsionLeverFloor = 1.0f;
  ClothIntegrator integrator = ClothIntegrator::kSymplecticEuler;
  /// XPBD substeps per time step dt (substeps per frame: stepsPerFrame * xpbdSubsteps)
  int xpbdSubsteps = 1;
  /// XPBD Gauss-Seidel sweeps over all constraints per substep (ClothXpbd.h: one leaves
  /// rest shapes ~(omega h)^2 too stretched, two remove that)
  int xpbdIterations = 1;

  /// @brief Reads the "cloth" section; the material is cloth.material unless @p material
  /// is given. Unknown names and out-of-range values throw UsageError naming the key.
  static ClothParams fromConfig(const Config& config, const std::string& material = "");

  /// @brief fromConfig on the project's defaults (configs/default.jsonc: the paper's
  /// constants, Sec. 5) with material @p name ("soft", "middle", "hard"): what tests,
  /// benchmarks and tools use instead of copying k and w. The defaults file is read once
  /// per process; UsageError for an unknown name.
  static ClothParams forMaterial(const std::string& name);

  /// @brief Areal density rho (kg/m^2) that gives m_ref per vertex on a regular
  /// (equilateral, valence-6) mesh of edge referenceEdgeM: each vertex owns a third of
  /// its six triangles, sqrt(3)/2 h^2, so rho = m_ref / (sqrt(3)/2 h^2)
  /// (2.887 kg/m^2 for the paper's 0.001 kg at 2 cm).
  double arealDensity() const;

  /// @brief Steps per frame for another frame rate: round(frameIntervalS / dt), >= 1.
  int stepsForFrameInterval(double frameIntervalS) const;

  /// @brief Empty if every value is in range, else the first problem ("cloth.dt_s must be
  /// > 0, got -1").
  std::string validate() const;
};

}  // namespace simulcap
