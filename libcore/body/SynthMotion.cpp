#include "body/SynthMotion.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "body/BodyMesh.h"
#include "body/DefaultBody.h"

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

double wrapAngle(double x) {
  double y = std::fmod(x + kPi, 2.0 * kPi);
  if (y <= 0.0) y += 2.0 * kPi;
  return y - kPi;
}

Eigen::Quaterniond toQuaternion(const Eigen::Vector3d& aa) {
  const double angle = aa.norm();
  if (angle < 1e-12)
    return Eigen::Quaterniond(1.0, 0.5 * aa.x(), 0.5 * aa.y(), 0.5 * aa.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, aa / angle));
}

Eigen::Vector3d toAxisAngle(Eigen::Quaterniond q) {
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return v * (2.0 * std::atan2(s, q.w()) / s);
}

Eigen::Vector3d rotX(double deg) { return Eigen::Vector3d(deg * kDeg, 0, 0); }

/// Axis-angle of Rot(a) * Rot(b).
Eigen::Vector3d compose(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return toAxisAngle(toQuaternion(a) * toQuaternion(b));
}

BodyPose interpolate(const BodyPose& a, const BodyPose& b, double s) {
  BodyPose out;
  for (int k = 0; k < kJointCount; ++k)
    out.rotations[k] =
        toAxisAngle(toQuaternion(a.rotations[k]).slerp(s, toQuaternion(b.rotations[k])));
  out.translation = (1.0 - s) * a.translation + s * b.translation;
  return out;
}

int frameCountFor(double durationSeconds, double fps) {
  return std::max(2, static_cast<int>(std::lround(durationSeconds * fps)) + 1);
}

// ---------------------------------------------------------------------------------------
// Deterministic random numbers (splitmix64; no <random> distributions, whose results are
// implementation-defined).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  int below(int n) { return static_cast<int>(uniform() * n) % n; }

 private:
  std::uint64_t state_;
};

// ---------------------------------------------------------------------------------------
// Key poses of the procedural performance. Built for the left side, mirrored for the right.

int mirrorJoint(int k) {
  switch (k) {
    case kLeftHip:
      return kRightHip;
    case kRightHip:
      return kLeftHip;
    case kLeftKnee:
      return kRightKnee;
    case kRightKnee:
      return kLeftKnee;
    case kLeftAnkle:
      return kRightAnkle;
    case kRightAnkle:
      return kLeftAnkle;
    case kLeftFoot:
      return kRightFoot;
    case kRightFoot:
      return kLeftFoot;
    case kLeftCollar:
      return kRightCollar;
    case kRightCollar:
      return kLeftCollar;
    case kLeftShoulder:
      return kRightShoulder;
    case kRightShoulder:
      return kLeftShoulder;
    case kLeftElbow:
      return kRightElbow;
    case kRightElbow:
      return kLeftElbow;
    case kLeftWrist:
      return kRightWrist;
    case kRightWrist:
      return kLeftWrist;
    case kLeftHand:
      return kRightHand;
    case kRightHand:
      return kLeftHand;
    default:
      return k;
  }
}

/// Reflection x -> -x: joints swap sides, axis-angles (x, y, z) -> (x, -y, -z).
BodyPose mirrorPose(const BodyPose& p) {
  BodyPose m;
  for (int k = 0; k < kJointCount; ++k) {
    const Eigen::Vector3d& r = p.rotations[k];
    m.rotations[mirrorJoint(k)] = Eigen::Vector3d(r.x(), -r.y(), -r.z());
  }
  m.translation = Eigen::Vector3d(-p.translation.x(), p.translation.y(), p.translation.z());
  return m;
}

struct Key {
  BodyPose pose;
  double stance = 0.5;    ///< weight of the left foot in the planting (right: 1 - stance)
  double duration = 0.0;  ///< nominal seconds of the transition into this key
};

Key mirrorKey(const Key& k) { return {mirrorPose(k.pose), 1.0 - k.stance, k.duration}; }

Eigen::Matrix3d globalRotation(const BodyPose& pose, int joint) {
  Eigen::Matrix3d r = axisAngleToMatrix(pose.rotations[joint]);
  for (int p = kJointParents[joint]; p >= 0; p = kJointParents[p])
    r = axisAngleToMatrix(pose.rotations[p]) * r;
  return r;
}

/// World direction of an arm: elevation from hanging straight down (90 = horizontal),
/// azimuth from forward (+z) towards the arm's side (90 = straight sideways), then swung
/// forwards about the lateral axis by swingDeg.
Eigen::Vector3d armDirection(bool left, double elevationDeg, double azimuthDeg,
                             double swingDeg = 0) {
  const double e = elevationDeg * kDeg, a = azimuthDeg * kDeg;
  Eigen::Vector3d d(std::sin(e) * std::sin(a), -std::cos(e), std::sin(e) * std::cos(a));
  d = Eigen::AngleAxisd(-swingDeg * kDeg, Eigen::Vector3d::UnitX()) * d;
  if (!left) d.x() = -d.x();
  return d.normalized();
}

/// Points the upper arm along world direction @p dir (shortest arc from the T-pose bone
/// +-x, so the A-pose comes out as aPose()) given the pose's spine and collar rotations,
/// and flexes the elbow (forearm towards the front in the A-pose) by @p elbowDeg >= 0.
void setArm(BodyPose& pose, bool left, const Eigen::Vector3d& dir, double elbowDeg) {
  const int shoulder = left ? kLeftShoulder : kRightShoulder;
  const Eigen::Matrix3d parent = globalRotation(pose, kJointParents[shoulder]);
  const Eigen::Vector3d rest(left ? 1.0 : -1.0, 0.0, 0.0);
  pose.rotations[shoulder] =
      toAxisAngle(Eigen::Quaterniond::FromTwoVectors(rest, parent.transpose() * dir));
  pose.rotations[left ? kLeftElbow : kRightElbow] =
      Eigen::Vector3d(0.0, (left ? -1.0 : 1.0) * elbowDeg * kDeg, 0.0);
}

void setArms(BodyPose& pose, double elevationDeg, double azimuthDeg, double elbowDeg,
             double leftSwing = 0, double rightSwing = 0) {
  setArm(pose, true, armDirection(true, elevationDeg, azimuthDeg, leftSwing), elbowDeg);
  setArm(pose, false, armDirection(false, elevationDeg, azimuthDeg, rightSwing), elbowDeg);
}

struct SegmentContext {
  BodyPose aPose;
  double aPoseDegrees = 45.0;
  double legLength = 0.82;  ///< hip joint to ankle joint (rest)
  JointPositions rest;
  double stepLength = 0.25;
};

/// Lateral weight shift over the right foot by about @p dx metres with both feet planted
/// and flat: the legs, straight, tilt about z (left leg by asin(dx / leg length)) and the
/// pelvis rolls slightly (a four-bar linkage: hips, ankles; solved on the rest skeleton so
/// that both ankles stay exactly where they stand); spine1 rolls back so the torso stays
/// upright.
void shiftRight(BodyPose& p, const SegmentContext& c, double dx) {
  auto xy = [](const Eigen::Vector3d& v) { return Eigen::Vector2d(v.x(), v.y()); };
  auto rot = [](double t, const Eigen::Vector2d& v) {
    return Eigen::Vector2d(std::cos(t) * v.x() - std::sin(t) * v.y(),
                           std::sin(t) * v.x() + std::cos(t) * v.y());
  };
  const Eigen::Vector2d vl = xy(c.rest[kLeftAnkle] - c.rest[kLeftHip]);
  const Eigen::Vector2d vr = xy(c.rest[kRightAnkle] - c.rest[kRightHip]);
  const Eigen::Vector2d dh = xy(c.rest[kLeftHip] - c.rest[kRightHip]);
  const double left = std::asin(std::clamp(dx / c.legLength, -0.5, 0.5));
  double right = left, roll = 0;
  auto f = [&](double r, double q) {
    return Eigen::Vector2d(rot(q, dh) + rot(left, vl) - rot(r, vr) - (dh + vl - vr));
  };
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d f0 = f(right, roll);
    if (f0.norm() < 1e-13) break;
    const double h = 1e-7;
    Eigen::Matrix2d j;
    j.col(0) = (f(right + h, roll) - f0) / h;
    j.col(1) = (f(right, roll + h) - f0) / h;
    const Eigen::Vector2d d = j.fullPivLu().solve(-f0);
    right += d.x(), roll += d.y();
  }
  p.rotations[kPelvis] = Eigen::Vector3d(0, 0, roll);
  p.rotations[kSpine1] = Eigen::Vector3d(0, 0, -roll);
  p.rotations[kLeftHip] = Eigen::Vector3d(0, 0, left - roll);
  p.rotations[kRightHip] = Eigen::Vector3d(0, 0, right - roll);
  p.rotations[kLeftAnkle] = Eigen::Vector3d(0, 0, -left);
  p.rotations[kRightAnkle] = Eigen::Vector3d(0, 0, -right);
}

/// Left leg lifted: hip flexion (negative x), knee flexion (positive x), the ankle keeping
/// the sole about level; the lateral tilt of a preceding weight shift is kept at the hip.
void liftLeft(BodyPose& p, double hipFlexDeg, double kneeDeg) {
  p.rotations[kLeftHip] = compose(p.rotations[kLeftHip], rotX(-hipFlexDeg));
  p.rotations[kLeftKnee] = rotX(kneeDeg);
  p.rotations[kLeftAnkle] = compose(rotX(hipFlexDeg - kneeDeg), p.rotations[kLeftAnkle]);
}

/// Split stance: the left ankle @p step metres ahead of the right, both legs straight and
/// the feet flat on the floor at the same height (solved on the rest skeleton), pelvis
/// centred. Returns the hip pitch angles (radians) in @p left / @p right.
void splitAngles(const SegmentContext& c, double step, double& left, double& right) {
  const Eigen::Vector3d vl = c.rest[kLeftAnkle] - c.rest[kLeftHip];
  const Eigen::Vector3d vr = c.rest[kRightAnkle] - c.rest[kRightHip];
  const Eigen::Vector3d& hl = c.rest[kLeftHip];
  const Eigen::Vector3d& hr = c.rest[kRightHip];
  // Targets: the ankles at their rest height difference (0 for a symmetric body) and the
  // left one @p step ahead of where it stands at rest.
  const double dy = c.rest[kLeftAnkle].y() - c.rest[kRightAnkle].y();
  const double dz = c.rest[kLeftAnkle].z() - c.rest[kRightAnkle].z() + step;
  auto rx = [](double t, const Eigen::Vector3d& v) {
    return Eigen::Vector2d(std::cos(t) * v.y() - std::sin(t) * v.z(),
                           std::sin(t) * v.y() + std::cos(t) * v.z());  // (y, z)
  };
  const double a0 = std::asin(std::clamp(step / (2.0 * c.legLength), -0.9, 0.9));
  left = -a0, right = a0;
  for (int it = 0; it < 30; ++it) {
    auto f = [&](double l, double r) {
      const Eigen::Vector2d pl = rx(l, vl), pr = rx(r, vr);
      return Eigen::Vector2d(hl.y() + pl.x() - hr.y() - pr.x() - dy,
                             hl.z() + pl.y() - hr.z() - pr.y() - dz);
    };
    const Eigen::Vector2d f0 = f(left, right);
    if (f0.norm() < 1e-12) break;
    const double h = 1e-7;
    Eigen::Matrix2d j;
    j.col(0) = (f(left + h, right) - f0) / h;
    j.col(1) = (f(left, right + h) - f0) / h;
    const Eigen::Vector2d d = j.fullPivLu().solve(-f0);
    left += d.x(), right += d.y();
  }
}

std::vector<Key> segmentKeys(PerformanceSegment s, const SegmentContext& c, double a) {
  const BodyPose& A = c.aPose;
  std::vector<Key> keys;
  auto add = [&](const BodyPose& p, double stance, double duration) {
    keys.push_back({p, stance, duration});
  };
  switch (s) {
    case PerformanceSegment::kFrontArmRaise: {
      BodyPose p = A;
      setArms(p, std::min(90.0 * a, 100.0), 15.0, 15.0 * a);
      add(p, 0.5, 0.8);
      add(A, 0.5, 0.8);
      break;
    }
    case PerformanceSegment::kSideArmRaise: {
      BodyPose p = A;
      setArms(p, std::min(100.0 * a, 110.0), 80.0, 10.0 * a);
      add(p, 0.5, 0.7);
      add(A, 0.5, 0.7);
      break;
    }
    case PerformanceSegment::kTorsoTwist: {
      auto twist = [&](double sign) {
        BodyPose p = A;
        for (int k : {kSpine1, kSpine2, kSpine3})
          p.rotations[k] = Eigen::Vector3d(0, sign * 12.0 * a * kDeg, 0);
        for (int k : {kNeck, kHead}) p.rotations[k] = Eigen::Vector3d(0, sign * 4.0 * a * kDeg, 0);
        return p;
      };
      add(twist(1.0), 0.5, 0.55);
      add(twist(-1.0), 0.5, 0.8);
      add(A, 0.5, 0.55);
      break;
    }
    case PerformanceSegment::kForwardBend: {
      BodyPose p = A;
      const double pelvis = 20.0 * a, leg = -4.0 * a;  // leg pitch < 0: hips behind the feet
      p.rotations[kPelvis] = rotX(pelvis);
      for (int k : {kLeftHip, kRightHip}) p.rotations[k] = rotX(leg - pelvis);
      for (int k : {kLeftAnkle, kRightAnkle}) p.rotations[k] = rotX(-leg);
      for (int k : {kSpine1, kSpine2, kSpine3}) p.rotations[k] = rotX(10.0 * a);
      p.rotations[kNeck] = rotX(5.0 * a);
      p.rotations[kHead] = rotX(-5.0 * a);
      setArms(p, 30.0, 80.0, 10.0);
      add(p, 0.5, 0.75);
      add(A, 0.5, 0.75);
      break;
    }
    case PerformanceSegment::kKneeBend: {
      BodyPose p = A;
      const double pelvis = 12.0 * a, thigh = -40.0 * a, shin = 25.0 * a;  // world pitches
      p.rotations[kPelvis] = rotX(pelvis);
      for (int k : {kLeftHip, kRightHip}) p.rotations[k] = rotX(thigh - pelvis);
      for (int k : {kLeftKnee, kRightKnee}) p.rotations[k] = rotX(shin - thigh);
      for (int k : {kLeftAnkle, kRightAnkle}) p.rotations[k] = rotX(-shin);
      for (int k : {kSpine1, kSpine2, kSpine3}) p.rotations[k] = rotX(4.0 * a);
      setArms(p, 75.0, 20.0, 15.0);
      add(p, 0.5, 0.8);
      add(A, 0.5, 0.8);
      break;
    }
    case PerformanceSegment::kStepsInPlace: {
      const double dx = 0.035 * a;
      BodyPose shiftR = A;
      shiftRight(shiftR, c, dx);
      BodyPose liftL = shiftR;
      liftLeft(liftL, 35.0 * a, 60.0 * a);
      setArms(liftL, c.aPoseDegrees, 90.0, 0.0, -10.0 * a, 10.0 * a);
      const Key kShiftR{shiftR, 0.0, 0.35}, kLiftL{liftL, 0.0, 0.45}, kDownL{shiftR, 0.0, 0.45};
      keys = {kShiftR, kLiftL, kDownL};
      Key shiftL = mirrorKey(kShiftR);
      shiftL.duration = 0.45;
      keys.push_back(shiftL);
      keys.push_back(mirrorKey(kLiftL));
      keys.push_back(mirrorKey(kDownL));
      add(A, 0.5, 0.35);
      break;
    }
    case PerformanceSegment::kStepForwardBack: {
      BodyPose shiftR = A;
      shiftRight(shiftR, c, 0.035 * a);
      BodyPose lift = shiftR;
      liftLeft(lift, 30.0 * a, 45.0 * a);
      setArms(lift, c.aPoseDegrees, 90.0, 0.0, -10.0 * a, 10.0 * a);
      double left = 0, right = 0;
      splitAngles(c, c.stepLength * a, left, right);
      BodyPose split = A;
      split.rotations[kLeftHip] = Eigen::Vector3d(left, 0, 0);
      split.rotations[kLeftAnkle] = Eigen::Vector3d(-left, 0, 0);
      split.rotations[kRightHip] = Eigen::Vector3d(right, 0, 0);
      split.rotations[kRightAnkle] = Eigen::Vector3d(-right, 0, 0);
      setArms(split, c.aPoseDegrees, 90.0, 5.0, -6.0 * a, 6.0 * a);
      // The right foot stays put throughout (stance 0); the left lands where the split
      // puts it, flat on the floor.
      add(shiftR, 0.0, 0.35);
      add(lift, 0.0, 0.4);
      add(split, 0.0, 0.45);
      add(lift, 0.0, 0.45);
      add(shiftR, 0.0, 0.35);
      add(A, 0.5, 0.35);
      break;
    }
    case PerformanceSegment::kCount:
      break;
  }
  return keys;
}

double keySeconds(const std::vector<Key>& keys) {
  double t = 0;
  for (const Key& k : keys) t += k.duration;
  return t;
}

}  // namespace

// ---------------------------------------------------------------------------------------

double rootYaw(const BodyPose& pose) {
  const Eigen::Matrix3d r = axisAngleToMatrix(pose.rotations[kPelvis]);
  const Eigen::Vector3d f = r.col(2);
  if (std::hypot(f.x(), f.z()) > 1e-6) return std::atan2(f.x(), f.z());
  const Eigen::Vector3d l = r.col(0);
  return std::atan2(-l.z(), l.x());
}

std::vector<double> rootYawPerFrame(const PoseSequence& sequence) {
  std::vector<double> out;
  out.reserve(sequence.frames.size());
  double previous = 0;
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
    const double raw = rootYaw(sequence.frames[i]);
    out.push_back(i == 0 ? raw : out.back() + wrapAngle(raw - previous));
    previous = raw;
  }
  return out;
}

BodyPose standingAPose(double armDegrees, double legDegrees, const JointPositions& rest) {
  if (!(legDegrees >= 0.0 && legDegrees <= 30.0))
    throw std::invalid_argument("standingAPose: leg abduction must be in [0, 30] degrees");
  BodyPose p = aPose(armDegrees);
  if (legDegrees == 0.0) return p;
  const double a = legDegrees * kDeg;
  p.rotations[kLeftHip] = Eigen::Vector3d(0, 0, a);  // the left leg (+x side) outwards
  p.rotations[kRightHip] = Eigen::Vector3d(0, 0, -a);
  p.rotations[kLeftAnkle] = Eigen::Vector3d(0, 0, -a);  // foot back to its rest orientation
  p.rotations[kRightAnkle] = Eigen::Vector3d(0, 0, a);
  const JointPositions j = posedJoints(rest, p);
  const double rise = std::min(j[kLeftAnkle].y() - rest[kLeftAnkle].y(),
                               j[kRightAnkle].y() - rest[kRightAnkle].y());
  p.translation = Eigen::Vector3d(0, -rise, 0);
  return p;
}

PoseSequence turnaroundMotion(const TurnaroundOptions& o) {
  if (!(o.durationSeconds > 0) || !(o.fps > 0))
    throw std::invalid_argument("turnaroundMotion: duration and fps must be positive");
  if (!(o.legAbductionDegrees >= 0.0 && o.legAbductionDegrees <= 30.0))
    throw std::invalid_argument("turnaroundMotion: legAbductionDegrees must be in [0, 30]");
  if (!(o.easeFraction > 0 && o.easeFraction <= 0.5))
    throw std::invalid_argument("turnaroundMotion: easeFraction must be in (0, 0.5]");
  if (!std::isfinite(o.turnDegrees) || !std::isfinite(o.swayDegrees) || !(o.swayPeriodSeconds > 0))
    throw std::invalid_argument("turnaroundMotion: bad turn, sway or sway period");
  const int n = frameCountFor(o.durationSeconds, o.fps);
  const double duration = (n - 1) / o.fps;  // whole frames
  const double e = o.easeFraction, vmax = 1.0 / (1.0 - e);
  // Progress in [0, 1] of normalised time: the rate is a raised-cosine ramp over [0, e],
  // constant, and a ramp down over [1 - e, 1].
  auto ramp = [&](double tau) {
    return vmax * (0.5 * tau - e / (2.0 * kPi) * std::sin(kPi * tau / e));
  };
  auto progress = [&](double tau) {
    if (tau <= e) return ramp(tau);
    if (tau >= 1.0 - e) return 1.0 - ramp(1.0 - tau);
    return vmax * (0.5 * e + (tau - e));
  };
  const BodyPose a = standingAPose(o.aPoseDegrees, o.legAbductionDegrees,
                                   o.restJoints ? *o.restJoints : defaultBodyGeneratorJoints());
  PoseSequence seq;
  seq.fps = o.fps;
  seq.source = "synthetic:turnaround";
  seq.frames.reserve(n);
  for (int i = 0; i < n; ++i) {
    BodyPose p = a;
    if (i > 0 && i < n - 1) {
      const double tau = static_cast<double>(i) / (n - 1), t = tau * duration;
      double yaw = wrapAngle(o.turnDegrees * kDeg * progress(tau));
      if (std::abs(yaw) < 1e-12) yaw = 0.0;
      p.rotations[kPelvis] = Eigen::Vector3d(0, yaw, 0);
      const double window = std::pow(std::sin(kPi * tau), 2);
      const double side =
          o.swayDegrees * kDeg * window * std::sin(2.0 * kPi * t / o.swayPeriodSeconds);
      const double front = 0.5 * o.swayDegrees * kDeg * window *
                           std::sin(2.0 * kPi * t / (1.37 * o.swayPeriodSeconds) + 1.0);
      for (int k : {kSpine1, kSpine2, kSpine3})
        p.rotations[k] = Eigen::Vector3d(front / 3, 0, side / 3);
    } else if (i == n - 1) {
      const double yaw = wrapAngle(o.turnDegrees * kDeg);
      p.rotations[kPelvis] = Eigen::Vector3d(0, std::abs(yaw) < 1e-12 ? 0.0 : yaw, 0);
    }
    seq.frames.push_back(p);
  }
  return seq;
}

const char* performanceSegmentName(PerformanceSegment s) {
  switch (s) {
    case PerformanceSegment::kFrontArmRaise:
      return "front_arm_raise";
    case PerformanceSegment::kSideArmRaise:
      return "side_arm_raise";
    case PerformanceSegment::kTorsoTwist:
      return "torso_twist";
    case PerformanceSegment::kForwardBend:
      return "forward_bend";
    case PerformanceSegment::kStepsInPlace:
      return "steps_in_place";
    case PerformanceSegment::kStepForwardBack:
      return "step_forward_back";
    case PerformanceSegment::kKneeBend:
      return "knee_bend";
    case PerformanceSegment::kCount:
      break;
  }
  return "unknown";
}

std::optional<PerformanceSegment> performanceSegmentFromName(const std::string& name) {
  for (PerformanceSegment s : allPerformanceSegments())
    if (name == performanceSegmentName(s)) return s;
  return std::nullopt;
}

std::vector<PerformanceSegment> allPerformanceSegments() {
  std::vector<PerformanceSegment> out;
  for (int i = 0; i < static_cast<int>(PerformanceSegment::kCount); ++i)
    out.push_back(static_cast<PerformanceSegment>(i));
  return out;
}

PoseSequence proceduralPerformance(const PerformanceOptions& o) {
  if (!(o.durationSeconds > 0) || !(o.fps > 0))
    throw std::invalid_argument("proceduralPerformance: duration and fps must be positive");
  if (!(o.amplitudeJitter >= 0 && o.amplitudeJitter <= 0.5))
    throw std::invalid_argument("proceduralPerformance: amplitudeJitter must be in [0, 0.5]");
  if (!(o.stepLength >= 0 && o.stepLength <= 0.5))
    throw std::invalid_argument("proceduralPerformance: stepLength must be in [0, 0.5] m");
  if (!(o.aPoseDegrees >= 0 && o.aPoseDegrees <= 90))
    throw std::invalid_argument("proceduralPerformance: aPoseDegrees must be in [0, 90]");
  for (PerformanceSegment s : o.segments)
    if (static_cast<int>(s) < 0 || s >= PerformanceSegment::kCount)
      throw std::invalid_argument("proceduralPerformance: unknown segment");

  SegmentContext c;
  c.aPose = aPose(o.aPoseDegrees);
  c.aPoseDegrees = o.aPoseDegrees;
  c.rest = o.restJoints ? *o.restJoints : defaultBodyGeneratorJoints();
  c.legLength = 0.5 * ((c.rest[kLeftAnkle] - c.rest[kLeftHip]).norm() +
                       (c.rest[kRightAnkle] - c.rest[kRightHip]).norm());
  c.stepLength = o.stepLength;
  const std::vector<PerformanceSegment> segments =
      o.segments.empty() ? allPerformanceSegments() : o.segments;

  double nominal = 0;
  for (PerformanceSegment s : segments) nominal += keySeconds(segmentKeys(s, c, 1.0));
  const int rounds = std::max(1, static_cast<int>(std::lround(o.durationSeconds / nominal)));

  Rng rng(o.seed);
  std::vector<Key> keys{{c.aPose, 0.5, 0.0}};
  for (int r = 0; r < rounds; ++r) {
    std::vector<PerformanceSegment> order = segments;
    if (o.shuffleSegments)
      for (int i = static_cast<int>(order.size()) - 1; i > 0; --i)
        std::swap(order[i], order[rng.below(i + 1)]);
    for (PerformanceSegment s : order) {
      const double amplitude = 1.0 + o.amplitudeJitter * (2.0 * rng.uniform() - 1.0);
      const bool mirror = o.randomSide && rng.uniform() < 0.5;
      for (const Key& k : segmentKeys(s, c, amplitude)) keys.push_back(mirror ? mirrorKey(k) : k);
    }
  }

  const int n = frameCountFor(o.durationSeconds, o.fps);
  const double duration = (n - 1) / o.fps;
  const double scale = duration / (rounds * nominal);
  std::vector<double> times{0.0};
  for (std::size_t k = 1; k < keys.size(); ++k)
    times.push_back(times.back() + keys[k].duration * scale);
  times.back() = duration;

  // Planting: the root translation that puts the standing foot's (feet's) ankle at its rest
  // place, the stance weight blending the two feet (only ever changed while both stand).
  auto plant = [&](BodyPose& p, double stance) {
    p.translation.setZero();
    const JointPositions j = posedJoints(c.rest, p);
    p.translation = stance * (c.rest[kLeftAnkle] - j[kLeftAnkle]) +
                    (1.0 - stance) * (c.rest[kRightAnkle] - j[kRightAnkle]);
  };

  PoseSequence seq;
  seq.fps = o.fps;
  seq.source = "synthetic:performance seed " + std::to_string(o.seed);
  seq.frames.reserve(n);
  std::size_t k = 0;
  for (int i = 0; i < n; ++i) {
    if (i == 0 || i == n - 1) {
      seq.frames.push_back(c.aPose);
      continue;
    }
    const double t = i * duration / (n - 1);
    while (k + 2 < times.size() && t >= times[k + 1]) ++k;
    const double span = times[k + 1] - times[k];
    const double s = smoothstep(span > 0 ? (t - times[k]) / span : 1.0);
    BodyPose p = interpolate(keys[k].pose, keys[k + 1].pose, s);
    plant(p, (1.0 - s) * keys[k].stance + s * keys[k + 1].stance);
    seq.frames.push_back(p);
  }
  return seq;
}

PoseSequence blendSequences(const PoseSequence& a, const PoseSequence& b, int blendFrames,
                            const JointPositions* rest) {
  if (a.frames.empty() || b.frames.empty())
    throw std::invalid_argument("blendSequences: empty sequence");
  if (blendFrames < 0) throw std::invalid_argument("blendSequences: negative blendFrames");
  if (std::abs(a.fps - b.fps) > 1e-9)
    throw std::invalid_argument("blendSequences: frame rates differ (" + std::to_string(a.fps) +
                                " and " + std::to_string(b.fps) + " Hz); resample first");
  PoseSequence out;
  out.fps = a.fps;
  out.source = a.source.empty()   ? b.source
               : b.source.empty() ? a.source
                                  : a.source + " + " + b.source;
  out.frames.reserve(a.frames.size() + blendFrames + b.frames.size());
  out.frames = a.frames;
  // Height of the lower ankle above its rest height.
  auto footLift = [&](const BodyPose& p) {
    const JointPositions j = posedJoints(*rest, p);
    return std::min(j[kLeftAnkle].y() - (*rest)[kLeftAnkle].y(),
                    j[kRightAnkle].y() - (*rest)[kRightAnkle].y());
  };
  const double liftA = rest ? footLift(a.frames.back()) : 0.0;
  const double liftB = rest ? footLift(b.frames.front()) : 0.0;
  for (int k = 1; k <= blendFrames; ++k) {
    const double s = smoothstep(static_cast<double>(k) / (blendFrames + 1));
    BodyPose p = interpolate(a.frames.back(), b.frames.front(), s);
    if (rest) p.translation.y() += (1.0 - s) * liftA + s * liftB - footLift(p);
    out.frames.push_back(p);
  }
  out.frames.insert(out.frames.end(), b.frames.begin(), b.frames.end());
  return out;
}

PoseSequence alignClipStart(const PoseSequence& clip, const ClipStart& target) {
  PoseSequence out = clip;
  if (clip.frames.empty()) return out;
  const int m = std::clamp(target.headingFrames, 1, static_cast<int>(clip.frames.size()));
  double sx = 0, cx = 0;
  for (int i = 0; i < m; ++i) {
    const double y = rootYaw(clip.frames[i]);
    sx += std::sin(y), cx += std::cos(y);
  }
  const double delta = target.yawDegrees * kDeg - std::atan2(sx, cx);
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(delta, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d t0 = clip.frames.front().translation;
  const Eigen::Vector3d from(t0.x(), 0.0, t0.z()), to(target.x, 0.0, target.z);
  for (BodyPose& p : out.frames) {
    p.rotations[kPelvis] = matrixToAxisAngle(turn * axisAngleToMatrix(p.rotations[kPelvis]));
    p.translation = turn * (p.translation - from) + to;
  }
  return out;
}

}  // namespace simulcap
