#include "body/Retarget.h"

#include <algorithm>
#include <cmath>
#include <cctype>

#include "base/Error.h"
#include "base/Json.h"
#include "base/Log.h"

namespace simulcap {

namespace {

/// The child that continues each SMPL joint's chain (-1 at the end of a chain). The
/// bone joint -> chain child gives the rest direction used for the alignment A_k.
constexpr std::array<int, kJointCount> kChainChild = {
    kSpine1,        // pelvis
    kLeftKnee,      // left_hip
    kRightKnee,     // right_hip
    kSpine2,        // spine1
    kLeftAnkle,     // left_knee
    kRightAnkle,    // right_knee
    kSpine3,        // spine2
    kLeftFoot,      // left_ankle
    kRightFoot,     // right_ankle
    kNeck,          // spine3
    -1,             // left_foot
    -1,             // right_foot
    kHead,          // neck
    kLeftShoulder,  // left_collar
    kRightShoulder, // right_collar
    -1,             // head
    kLeftElbow,     // left_shoulder
    kRightElbow,    // right_shoulder
    kLeftWrist,     // left_elbow
    kRightWrist,    // right_elbow
    kLeftHand,      // left_wrist
    kRightHand,     // right_wrist
    -1,             // left_hand
    -1};            // right_hand

constexpr double kMinBone = 1e-6;

/// Joints of the leg and arm chains, where rest poses differ as poses (legs apart, arms
/// down, T-pose), as opposed to the axial chain and the feet.
bool isLimbJoint(int k) {
  switch (k) {
    case kLeftHip: case kRightHip: case kLeftKnee: case kRightKnee:
    case kLeftCollar: case kRightCollar: case kLeftShoulder: case kRightShoulder:
    case kLeftElbow: case kRightElbow: case kLeftWrist: case kRightWrist:
      return true;
    default:
      return false;
  }
}  // file units; shorter offsets count as zero-length

BvhNameMap makeMap(const char* name, const std::array<const char*, kJointCount>& names) {
  BvhNameMap m;
  m.name = name;
  m.cmu = true;
  for (int k = 0; k < kJointCount; ++k) m.bvhJoint[k] = names[k];
  return m;
}

bool equalsNoCase(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

int depthOf(int k) {
  int d = 0;
  while (kJointParents[k] >= 0) k = kJointParents[k], ++d;
  return d;
}

/// Largest joint rotation change (degrees) between frames a and b.
double rotationJump(const BvhMotion& m, int a, int b) {
  double worst = 0.0;
  for (const BvhJoint& j : m.joints) {
    if (j.channels.empty()) continue;
    const Eigen::Matrix3d r =
        bvhLocalRotation(j, m.frame(a)).transpose() * bvhLocalRotation(j, m.frame(b));
    const double cosAngle = std::clamp((r.trace() - 1.0) * 0.5, -1.0, 1.0);
    worst = std::max(worst, std::acos(cosAngle) * (180.0 / M_PI));
  }
  return worst;
}

/// Index of the nearest signed axis: returns axis (0..2) and sign in @p sign.
int snapAxis(const Eigen::Vector3d& v, int exclude, double& sign) {
  int best = -1;
  for (int i = 0; i < 3; ++i) {
    if (i == exclude) continue;
    if (best < 0 || std::fabs(v[i]) > std::fabs(v[best])) best = i;
  }
  sign = v[best] < 0.0 ? -1.0 : 1.0;
  return best;
}

/// End of the BVH bone that starts at joint @p from and heads for @p target (a BVH joint
/// or -1): target's rest position when distinct, else the first joint down the first-child
/// chain (from target, or from @p from) that is not at @p from's position.
std::optional<Eigen::Vector3d> boneEnd(const BvhMotion& m, const std::vector<Eigen::Vector3d>& rest,
                                       const std::vector<std::vector<int>>& children, int from,
                                       int target) {
  int node = target >= 0 ? target : from;
  for (int guard = 0; guard < static_cast<int>(m.joints.size()) + 1; ++guard) {
    if (node != from && (rest[node] - rest[from]).norm() > kMinBone) return rest[node];
    if (children[node].empty()) return std::nullopt;
    node = children[node].front();
  }
  return std::nullopt;
}

double snapFps(double fps) {
  const double r = std::round(fps);
  return (r > 0.0 && std::fabs(fps - r) <= 1e-4 * fps) ? r : fps;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const size_t i = static_cast<size_t>(std::floor(p * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}


/// Applies the rigid world motion x -> R (x - o) + o2 to every pose (root rotation and
/// translation; FK: G_0 = [R0 | J0 + t]).
void transformWorld(PoseSequence& seq, const JointPositions& rest, const Eigen::Matrix3d& R,
                    const Eigen::Vector3d& o, const Eigen::Vector3d& o2) {
  for (BodyPose& pose : seq.frames) {
    const Eigen::Matrix3d r0 = R * axisAngleToMatrix(pose.rotations[kPelvis]);
    pose.rotations[kPelvis] = matrixToAxisAngle(r0);
    pose.translation = R * (rest[kPelvis] + pose.translation - o) + o2 - rest[kPelvis];
  }
}

/// Puts the motion on the floor y = 0 by its foot contacts (see RetargetOptions::restFloorY).
void placeOnFloor(PoseSequence& seq, const JointPositions& rest, double restFloorY, bool level,
                  RetargetInfo& info) {
  constexpr double kContactSpeed = 0.2;   // m/s, horizontal
  constexpr double kInlier = 0.03;        // m, contact residual to the plane
  constexpr double kMaxTiltDeg = 3.0;
  constexpr double kRidge = 0.1;          // m^2 per contact: slopes need ~0.3 m of extent
  const int n = static_cast<int>(seq.frames.size());
  if (n == 0) return;
  std::vector<JointPositions> jp(static_cast<size_t>(n));
  for (int f = 0; f < n; ++f) jp[f] = posedJoints(rest, seq.frames[f]);
  auto clearance = [&](int f, int j) { return jp[f][j].y() - (rest[j].y() - restFloorY); };

  struct Contact {
    double x, z, c;
  };
  std::vector<Contact> contacts;
  std::vector<double> lowest(static_cast<size_t>(n), 1e300);
  for (auto [ankle, foot] : {std::pair{kLeftAnkle, kLeftFoot}, std::pair{kRightAnkle, kRightFoot}}) {
    for (int f = 0; f < n; ++f) {
      const double ca = clearance(f, ankle), cf = clearance(f, foot);
      const int j = ca <= cf ? ankle : foot;
      const double c = std::min(ca, cf);
      lowest[f] = std::min(lowest[f], c);
      if (n < 2) continue;
      const int f0 = std::max(0, f - 1), f1 = std::min(n - 1, f + 1);
      Eigen::Vector3d v = jp[f1][j] - jp[f0][j];
      v.y() = 0.0;
      const double speed = v.norm() * seq.fps / (f1 - f0);
      if (speed < kContactSpeed) contacts.push_back({jp[f][j].x(), jp[f][j].z(), c});
    }
  }

  // Robust plane c = a x + b z + d through the contacts, starting from a level floor at the
  // 10th percentile of the lowest clearance.
  double a = 0.0, b = 0.0, d = percentile(lowest, 0.1);
  double cx = 0.0, cz = 0.0;
  int inliers = 0;
  for (int iter = 0; iter < 5; ++iter) {
    std::vector<const Contact*> in;
    for (const Contact& k : contacts) {
      if (std::fabs(k.c - (a * k.x + b * k.z + d)) < kInlier) in.push_back(&k);
    }
    if (in.size() < 20) break;
    inliers = static_cast<int>(in.size());
    double mx = 0, mz = 0, mc = 0;
    for (const Contact* k : in) mx += k->x, mz += k->z, mc += k->c;
    mx /= inliers, mz /= inliers, mc /= inliers;
    cx = mx, cz = mz;
    if (!level) {
      d = mc;
      continue;
    }
    Eigen::Matrix2d A = Eigen::Matrix2d::Identity() * kRidge * inliers;
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (const Contact* k : in) {
      const Eigen::Vector2d u(k->x - mx, k->z - mz);
      A += u * u.transpose();
      rhs += u * (k->c - mc);
    }
    const Eigen::Vector2d slope = A.ldlt().solve(rhs);
    a = slope.x(), b = slope.y();
    d = mc - a * mx - b * mz;
  }
  info.floorContacts = inliers;
  const double height = a * cx + b * cz + d;  // floor height at the contacts' centre
  double tilt = std::atan(std::hypot(a, b)) * (180.0 / M_PI);
  if (tilt > kMaxTiltDeg) {
    logWarning(seq.source + ": foot contacts suggest a floor tilted by " + std::to_string(tilt) +
               " degrees; not levelled");
    a = b = 0.0;
    tilt = 0.0;
  }
  const Eigen::Vector3d o(cx, height, cz), o2(cx, 0.0, cz);
  const Eigen::Vector3d normal = Eigen::Vector3d(-a, 1.0, -b).normalized();
  const Eigen::Matrix3d R =
      Eigen::Quaterniond::FromTwoVectors(normal, Eigen::Vector3d::UnitY()).toRotationMatrix();
  transformWorld(seq, rest, R, o, o2);
  info.floorOffset = -height;
  info.floorTilt = tilt;
}

}  // namespace

BvhNameMap cmuMotionBuilderNameMap() {
  return makeMap("cmu-motionbuilder",
                 {"Hips",          "LeftUpLeg",     "RightUpLeg",   "LowerBack",
                  "LeftLeg",       "RightLeg",      "Spine",        "LeftFoot",
                  "RightFoot",     "Spine1",        "LeftToeBase",  "RightToeBase",
                  "Neck1",         "LeftShoulder",  "RightShoulder", "Head",
                  "LeftArm",       "RightArm",      "LeftForeArm",  "RightForeArm",
                  "LeftFingerBase", "RightFingerBase", "",           ""});
}

BvhNameMap cmu3dsMaxNameMap() {
  return makeMap("cmu-3dsmax",
                 {"Hips",         "LeftHip",       "RightHip",    "lowerback",
                  "LeftKnee",     "RightKnee",     "Chest",       "LeftAnkle",
                  "RightAnkle",   "Chest2",        "LeftToe",     "RightToe",
                  "Neck",         "LeftCollar",    "RightCollar", "Head",
                  "LeftShoulder", "RightShoulder", "LeftElbow",   "RightElbow",
                  "lhand",        "rhand",         "",            ""});
}

int resolveBvhJoint(const BvhMotion& motion, const std::string& name) {
  if (name.empty()) return -1;
  const int exact = motion.findJoint(name);
  if (exact >= 0) return exact;
  int found = -1;
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    if (equalsNoCase(motion.joints[j].name, name)) {
      if (found >= 0) return -1;  // ambiguous
      found = static_cast<int>(j);
    }
  }
  return found;
}

bool nameMapFits(const BvhNameMap& map, const BvhMotion& motion, std::string* missing) {
  bool ok = true;
  for (int k = 0; k < kJointCount; ++k) {
    const std::string& n = map.bvhJoint[k];
    if (n.empty() || resolveBvhJoint(motion, n) >= 0) continue;
    if (missing) *missing += (ok ? "" : ", ") + n;
    ok = false;
  }
  return ok;
}

BvhNameMap detectNameMap(const BvhMotion& motion) {
  std::string missingMb, missingMax;
  BvhNameMap mb = cmuMotionBuilderNameMap();
  if (nameMapFits(mb, motion, &missingMb)) return mb;
  BvhNameMap max = cmu3dsMaxNameMap();
  if (nameMapFits(max, motion, &missingMax)) return max;
  throw InputError(motion.source,
                   "joint names match neither CMU convention (MotionBuilder-friendly lacks " +
                       missingMb + "; 3ds Max-friendly lacks " + missingMax +
                       "): supply a name map {\"smpl_joint\": \"bvh_joint\"}");
}

BvhNameMap readNameMap(const std::filesystem::path& path) {
  const OrderedJson json = readJsonFile(path);
  if (!json.is_object()) {
    throw InputError(path, "a name map is a JSON object {\"smpl_joint\": \"bvh_joint\"}, not " +
                               std::string(jsonTypeName(json)));
  }
  BvhNameMap map;
  map.name = path.string();
  for (auto it = json.begin(); it != json.end(); ++it) {
    const int k = jointIndex(it.key());
    if (k < 0) throw InputError(path, "unknown SMPL joint '" + it.key() + "' in the name map");
    if (it.value().is_null()) continue;
    if (!it.value().is_string()) {
      throw InputError(path, "name map entry '" + it.key() + "' must be a BVH joint name (string), not " +
                                 jsonTypeName(it.value()));
    }
    map.bvhJoint[k] = it.value().get<std::string>();
  }
  if (map.bvhJoint[kPelvis].empty()) {
    throw InputError(path, "the name map must map 'pelvis' to the BVH root joint");
  }
  return map;
}

bool hasSyntheticFirstFrame(const BvhMotion& motion) {
  if (motion.frameCount < 2) return false;
  bool allZero = true;
  for (const BvhJoint& j : motion.joints) {
    for (size_t c = 0; c < j.channels.size(); ++c) {
      if (static_cast<int>(j.channels[c]) >= 3 &&
          std::fabs(motion.frame(0)[j.firstChannel + static_cast<int>(c)]) > 1e-6) {
        allZero = false;
      }
    }
  }
  const double first = rotationJump(motion, 0, 1);
  if (allZero && first > 1.0) return true;
  double next = 0.0;
  for (int f = 1; f + 1 < motion.frameCount && f <= 5; ++f) {
    next = std::max(next, rotationJump(motion, f, f + 1));
  }
  return first > 10.0 && first > 4.0 * next;
}

PoseSequence retargetBvh(const BvhMotion& motion, const JointPositions& restJoints,
                         const RetargetOptions& options, RetargetInfo* infoOut) {
  RetargetInfo info;
  const BvhNameMap map = options.nameMap ? *options.nameMap : detectNameMap(motion);
  info.nameMap = map.name;

  // Resolve the map.
  std::array<int, kJointCount> bvh;
  for (int k = 0; k < kJointCount; ++k) {
    bvh[k] = resolveBvhJoint(motion, map.bvhJoint[k]);
    if (!map.bvhJoint[k].empty() && bvh[k] < 0) {
      throw InputError(motion.source, "name map '" + map.name + "' maps SMPL joint '" +
                                          kJointNames[k] + "' to '" + map.bvhJoint[k] +
                                          "', which is not a (unique) joint of this file");
    }
  }
  if (bvh[kPelvis] < 0) {
    throw InputError(motion.source, "name map '" + map.name + "' does not map the pelvis");
  }

  const std::vector<Eigen::Vector3d> rest = bvhRestPositions(motion);
  std::vector<std::vector<int>> children(motion.joints.size());
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    if (motion.joints[j].parent >= 0) children[motion.joints[j].parent].push_back(static_cast<int>(j));
  }

  // Axes: BVH -> body frame.
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
  if (options.bvhToBody) {
    C = *options.bvhToBody;
  } else {
    int top = -1;
    for (int k : {kHead, kNeck, kSpine3, kSpine2, kSpine1}) {
      if (bvh[k] >= 0 && (rest[bvh[k]] - rest[bvh[kPelvis]]).norm() > kMinBone) {
        top = k;
        break;
      }
    }
    int left = -1, right = -1;
    for (auto [l, r] : {std::pair{kLeftHip, kRightHip}, std::pair{kLeftShoulder, kRightShoulder},
                        std::pair{kLeftCollar, kRightCollar}}) {
      if (bvh[l] >= 0 && bvh[r] >= 0 && (rest[bvh[l]] - rest[bvh[r]]).norm() > kMinBone) {
        left = l, right = r;
        break;
      }
    }
    if (top >= 0 && left >= 0) {
      double upSign = 1.0, leftSign = 1.0;
      const int upAxis = snapAxis(rest[bvh[top]] - rest[bvh[kPelvis]], -1, upSign);
      const int leftAxis = snapAxis(rest[bvh[left]] - rest[bvh[right]], upAxis, leftSign);
      Eigen::Vector3d up = Eigen::Vector3d::Zero(), lf = Eigen::Vector3d::Zero();
      up[upAxis] = upSign;
      lf[leftAxis] = leftSign;
      C.row(0) = lf.transpose();
      C.row(1) = up.transpose();
      C.row(2) = lf.cross(up).transpose();
    } else {
      logWarning(motion.source.string() +
                 ": cannot tell up and left from the rest skeleton; assuming y up, facing +z");
    }
  }
  info.bvhToBody = C;

  // Unit.
  double unit = options.unitScale;
  if (!(unit > 0.0)) {
    if (map.cmu) {
      unit = kCmuUnitMetres;
    } else {
      double lo = 0.0, hi = 0.0;
      for (size_t j = 0; j < rest.size(); ++j) {
        const double y = C.row(1).dot(rest[j]);
        lo = j ? std::min(lo, y) : y;
        hi = j ? std::max(hi, y) : y;
      }
      const double height = hi - lo;
      unit = 1.0;
      if (height > 0.0) {
        double best = 1e300;
        for (double u : {1.0, 0.01, 0.001, 0.0254, kCmuUnitMetres}) {
          const double err = std::fabs(std::log(height * u / 1.7));
          if (err < best) best = err, unit = u;
        }
      }
      logInfo(motion.source.string() + ": assuming " + std::to_string(unit) +
              " m per BVH unit (rest height " + std::to_string(height * unit) + " m)");
    }
  }
  info.unitScale = unit;

  // Leg scale.
  double legScale = 1.0;
  if (options.scaleRootByLegLength) {
    double smplLeg = 0.0, bvhLeg = 0.0;
    int legs = 0;
    for (auto [h, k, a] : {std::array<int, 3>{kLeftHip, kLeftKnee, kLeftAnkle},
                           std::array<int, 3>{kRightHip, kRightKnee, kRightAnkle}}) {
      if (bvh[h] < 0 || bvh[k] < 0 || bvh[a] < 0) continue;
      smplLeg += (restJoints[k] - restJoints[h]).norm() + (restJoints[a] - restJoints[k]).norm();
      bvhLeg += unit * ((rest[bvh[k]] - rest[bvh[h]]).norm() + (rest[bvh[a]] - rest[bvh[k]]).norm());
      ++legs;
    }
    if (legs > 0 && bvhLeg > 0.0 && smplLeg > 0.0) {
      legScale = smplLeg / bvhLeg;
    } else {
      logWarning(motion.source.string() + ": no mapped legs; the root trajectory is not scaled");
    }
  }
  info.legScale = legScale;

  // Per-joint rest alignment A_k (body frame): SMPL rest bone -> BVH rest bone.
  std::array<Eigen::Matrix3d, kJointCount> align;
  for (int k = 0; k < kJointCount; ++k) {
    align[k].setIdentity();
    if (k == kPelvis || bvh[k] < 0 || kChainChild[k] < 0) continue;
    if (options.alignment == RestAlignment::kNone) continue;
    if (options.alignment == RestAlignment::kLimbs && !isLimbJoint(k)) continue;
    const int child = kChainChild[k];
    const Eigen::Vector3d e = restJoints[child] - restJoints[k];
    const auto end = boneEnd(motion, rest, children, bvh[k], bvh[child]);
    if (!end || e.norm() < 1e-9) continue;
    const Eigen::Vector3d d = C * (*end - rest[bvh[k]]);
    align[k] = Eigen::Quaterniond::FromTwoVectors(e, d).toRotationMatrix();
  }

  // Unmapped joints: share between the nearest mapped ancestor and the next mapped joint
  // down the chain, or follow the parent.
  struct Share {
    int from = -1, to = -1;
    double t = 0.0;
  };
  std::array<Share, kJointCount> share;
  for (int k = 0; k < kJointCount; ++k) {
    if (bvh[k] >= 0) continue;
    int a = kJointParents[k];
    while (a >= 0 && bvh[a] < 0) a = kJointParents[a];
    int d = kChainChild[k];
    while (d >= 0 && bvh[d] < 0) d = kChainChild[d];
    if (d >= 0 && a >= 0) {
      share[k].from = a;
      share[k].to = d;
      share[k].t = static_cast<double>(depthOf(k) - depthOf(a)) / (depthOf(d) - depthOf(a));
    }
  }

  // Hip centre (BVH joints and SMPL rest).
  const bool hips = bvh[kLeftHip] >= 0 && bvh[kRightHip] >= 0;
  const Eigen::Vector3d restCentre =
      hips ? Eigen::Vector3d(0.5 * (restJoints[kLeftHip] + restJoints[kRightHip])) : restJoints[kPelvis];
  const Eigen::Vector3d restCentreFromPelvis = restCentre - restJoints[kPelvis];

  // Frames.
  bool skip = false;
  if (options.firstFrame == FirstFrame::kSkip) skip = true;
  if (options.firstFrame == FirstFrame::kAuto) skip = hasSyntheticFirstFrame(motion);
  const int first = skip ? 1 : 0;
  if (motion.frameCount - first < 1) {
    throw InputError(motion.source, "no motion frames to retarget (Frames: " +
                                        std::to_string(motion.frameCount) + ")");
  }
  info.skippedFirstFrame = skip;
  info.sourceFps = snapFps(motion.fps());
  info.sourceFrames = motion.frameCount;

  PoseSequence out;
  out.fps = info.sourceFps;
  out.source = motion.source.string();
  out.frames.resize(static_cast<size_t>(motion.frameCount - first));
  const Eigen::Matrix3d Ct = C.transpose();
  const double trajScale = unit * legScale;
  std::vector<Eigen::Isometry3d> g;
  std::array<Eigen::Matrix3d, kJointCount> P;
  for (int f = first; f < motion.frameCount; ++f) {
    bvhGlobalTransforms(motion, motion.frame(f), g);
    for (int k = 0; k < kJointCount; ++k) {
      if (bvh[k] >= 0) P[k] = C * g[bvh[k]].linear() * Ct * align[k];
    }
    for (int k = 0; k < kJointCount; ++k) {
      if (bvh[k] >= 0) continue;
      if (share[k].from >= 0) {
        const Eigen::Quaterniond qa(P[share[k].from]), qb(P[share[k].to]);
        P[k] = qa.slerp(share[k].t, qb).toRotationMatrix();
      } else {
        P[k] = P[kJointParents[k]];
      }
    }
    BodyPose& pose = out.frames[static_cast<size_t>(f - first)];
    for (int k = 0; k < kJointCount; ++k) {
      const int p = kJointParents[k];
      pose.rotations[k] = matrixToAxisAngle(p < 0 ? P[k] : Eigen::Matrix3d(P[p].transpose() * P[k]));
    }
    const Eigen::Vector3d centre =
        hips ? Eigen::Vector3d(0.5 * (g[bvh[kLeftHip]].translation() + g[bvh[kRightHip]].translation()))
             : g[bvh[kPelvis]].translation();
    const Eigen::Vector3d world = trajScale * (C * centre);
    // Posed hip centre = J_pelvis + t + P_pelvis (centre_rest - J_pelvis) = world.
    pose.translation = world - restJoints[kPelvis] - P[kPelvis] * restCentreFromPelvis;
  }

  if (options.restFloorY) placeOnFloor(out, restJoints, *options.restFloorY, options.levelFloor, info);

  if (options.targetFps > 0.0 && std::fabs(options.targetFps - out.fps) > 1e-9) {
    out = resamplePoseSequence(out, options.targetFps);
  }
  if (infoOut) *infoOut = info;
  return out;
}

PoseSequence importBvh(const std::filesystem::path& path, const JointPositions& restJoints,
                       const RetargetOptions& options, RetargetInfo* info) {
  return retargetBvh(readBvh(path), restJoints, options, info);
}

PoseSequence resamplePoseSequence(const PoseSequence& poses, double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    throw UsageError("resampling rate must be positive, got " + std::to_string(fps));
  }
  if (!(poses.fps > 0.0)) throw UsageError("pose sequence has no positive frame rate");
  PoseSequence out;
  out.fps = fps;
  out.source = poses.source;
  const int n = static_cast<int>(poses.frames.size());
  if (n == 0) return out;
  const double ratio = poses.fps / fps;  // source frames per output frame
  const double duration = static_cast<double>(n - 1) / poses.fps;
  const int m = static_cast<int>(std::floor(duration * fps + 1e-6)) + 1;
  out.frames.resize(static_cast<size_t>(m));
  for (int i = 0; i < m; ++i) {
    double x = i * ratio;
    if (std::fabs(x - std::round(x)) < 1e-6) x = std::round(x);
    int i0 = static_cast<int>(std::floor(x));
    double a = x - i0;
    if (i0 >= n - 1) i0 = n - 1, a = 0.0;
    const BodyPose& p0 = poses.frames[static_cast<size_t>(i0)];
    BodyPose& q = out.frames[static_cast<size_t>(i)];
    if (a == 0.0) {
      q = p0;
      continue;
    }
    const BodyPose& p1 = poses.frames[static_cast<size_t>(i0 + 1)];
    for (int k = 0; k < kJointCount; ++k) {
      const Eigen::Quaterniond q0(axisAngleToMatrix(p0.rotations[k]));
      const Eigen::Quaterniond q1(axisAngleToMatrix(p1.rotations[k]));
      q.rotations[k] = matrixToAxisAngle(q0.slerp(a, q1).toRotationMatrix());
    }
    q.translation = (1.0 - a) * p0.translation + a * p1.translation;
  }
  return out;
}

}  // namespace simulcap
