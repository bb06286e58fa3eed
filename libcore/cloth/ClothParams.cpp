#include "cloth/ClothParams.h"

#include <cmath>
#include <sstream>

#include "base/Error.h"
#include "config/Config.h"

namespace simulcap {

const char* dampingModeName(DampingMode mode) {
  switch (mode) {
    case DampingMode::kForce:
      return "force";
    case DampingMode::kLinear:
      return "linear";
    case DampingMode::kPerStep:
      return "per_step";
  }
  return "?";
}

const char* integratorName(ClothIntegrator integrator) {
  switch (integrator) {
    case ClothIntegrator::kSymplecticEuler:
      return "symplectic_euler";
    case ClothIntegrator::kXpbd:
      return "xpbd";
  }
  return "?";
}

namespace {

DampingMode parseDampingMode(const std::string& s) {
  for (DampingMode m : {DampingMode::kForce, DampingMode::kLinear, DampingMode::kPerStep}) {
    if (s == dampingModeName(m)) return m;
  }
  throw UsageError("config key \"cloth.damping_mode\": unknown value \"" + s +
                   "\" (expected force, linear or per_step)");
}

ClothIntegrator parseIntegrator(const std::string& s) {
  if (s == integratorName(ClothIntegrator::kSymplecticEuler)) {
    return ClothIntegrator::kSymplecticEuler;
  }
  if (s == integratorName(ClothIntegrator::kXpbd)) return ClothIntegrator::kXpbd;
  throw UsageError("config key \"cloth.integrator\": unknown value \"" + s +
                   "\" (expected symplectic_euler or xpbd)");
}

template <class T>
std::string str(T v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

ClothParams ClothParams::fromConfig(const Config& config, const std::string& material) {
  ClothParams p;
  p.material = material.empty() ? config.get<std::string>("cloth.material") : material;
  const std::string key = "cloth.materials." + p.material;
  if (!config.has(key)) {
    std::string names;
    const OrderedJson materials = config.get<OrderedJson>("cloth.materials");
    for (const auto& item : materials.items()) {
      names += (names.empty() ? "" : ", ") + item.key();
    }
    throw UsageError("config key \"cloth.material\": unknown material \"" + p.material +
                     "\" (cloth.materials has " + names + ")");
  }
  p.stretchK = config.get<float>(key + ".stretch_k");
  p.torsionW = config.get<float>(key + ".torsion_w");
  p.dt = config.get<float>("cloth.dt_s");
  p.stepsPerFrame = config.get<int>("cloth.steps_per_frame");
  p.vertexMassKg = config.get<float>("cloth.vertex_mass_kg");
  p.referenceEdgeM = config.get<float>("cloth.reference_edge_m");
  p.dampingMode = parseDampingMode(config.get<std::string>("cloth.damping_mode"));
  p.damping = config.get<float>("cloth.damping");
  p.gravity = config.get<float>("cloth.gravity_m_s2");
  p.torsionLeverFloor = config.get<float>("cloth.torsion_lever_floor");
  p.integrator = parseIntegrator(config.get<std::string>("cloth.integrator"));
  p.xpbdSubsteps = config.get<int>("cloth.xpbd_substeps");
  p.xpbdIterations = config.get<int>("cloth.xpbd_iterations");
  const std::string problem = p.validate();
  if (!problem.empty()) throw UsageError("config: " + problem);
  return p;
}

ClothParams ClothParams::forMaterial(const std::string& name) {
  static const Config defaults = Config::loadDefaults(Config::defaultDirectory() / "default.jsonc");
  return fromConfig(defaults, name);
}

double ClothParams::arealDensity() const {
  const double h = referenceEdgeM;
  return vertexMassKg / (std::sqrt(3.0) / 2.0 * h * h);
}

int ClothParams::stepsForFrameInterval(double frameIntervalS) const {
  const long n = std::lround(frameIntervalS / dt);
  return n < 1 ? 1 : static_cast<int>(n);
}

std::string ClothParams::validate() const {
  auto positive = [](float v) { return std::isfinite(v) && v > 0.0f; };
  auto nonNegative = [](float v) { return std::isfinite(v) && v >= 0.0f; };
  if (!nonNegative(stretchK)) {
    return "cloth.materials." + material + ".stretch_k must be >= 0, got " + str(stretchK);
  }
  if (!nonNegative(torsionW)) {
    return "cloth.materials." + material + ".torsion_w must be >= 0, got " + str(torsionW);
  }
  if (!positive(dt)) return "cloth.dt_s must be > 0, got " + str(dt);
  if (stepsPerFrame < 1) return "cloth.steps_per_frame must be >= 1, got " + str(stepsPerFrame);
  if (!positive(vertexMassKg)) return "cloth.vertex_mass_kg must be > 0, got " + str(vertexMassKg);
  if (!positive(referenceEdgeM)) {
    return "cloth.reference_edge_m must be > 0, got " + str(referenceEdgeM);
  }
  if (!nonNegative(damping)) return "cloth.damping must be >= 0, got " + str(damping);
  if (dampingMode == DampingMode::kLinear && damping * dt >= 1.0f) {
    return "cloth.damping * cloth.dt_s must be < 1 for damping_mode linear, got " +
           str(damping * dt);
  }
  if (dampingMode == DampingMode::kPerStep && damping >= 1.0f) {
    return "cloth.damping must be < 1 for damping_mode per_step, got " + str(damping);
  }
  if (!nonNegative(gravity)) return "cloth.gravity_m_s2 must be >= 0, got " + str(gravity);
  if (!nonNegative(torsionLeverFloor)) {
    return "cloth.torsion_lever_floor must be >= 0, got " + str(torsionLeverFloor);
  }
  if (xpbdSubsteps < 1) return "cloth.xpbd_substeps must be >= 1, got " + str(xpbdSubsteps);
  if (xpbdIterations < 1) {
    return "cloth.xpbd_iterations must be >= 1, got " + str(xpbdIterations);
  }
  return {};
}

}  // namespace simulcap
