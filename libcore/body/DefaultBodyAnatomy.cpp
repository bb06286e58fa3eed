#include "body/DefaultBodyAnatomy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace simulcap::default_body {

namespace {

using Eigen::Vector3d;

constexpr double kFar = 1e3;           ///< distance of a culled limb
constexpr std::size_t kMaxLimbs = 32;  ///< bodyDistance keeps the distances on the stack

/// @brief Fritsch-Butland slopes of a monotone cubic Hermite spline, zero at both ends.
void monotoneSlopes(const std::vector<double>& t, const std::vector<double>& v,
                    std::vector<double>& m) {
  const std::size_t n = t.size();
  m.assign(n, 0.0);
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
    const double d0 = (v[k] - v[k - 1]) / h0, d1 = (v[k + 1] - v[k]) / h1;
    if (d0 * d1 <= 0.0) continue;
    m[k] = 3.0 * (h0 + h1) / ((2.0 * h1 + h0) / d0 + (h1 + 2.0 * h0) / d1);
  }
}

double smoothMin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - 0.25 * h * h * k;
}

/// @brief Index k of the station interval [t_k, t_k+1] holding @p t (clamped).
std::size_t stationInterval(const std::vector<Station>& s, double t) {
  std::size_t k = 0;
  while (k + 2 < s.size() && t > s[k + 1].t) ++k;
  return k;
}

/// @brief Frame with e along @p axis and u2 the part of @p reference orthogonal to it.
Eigen::Matrix3d limbFrame(const Vector3d& axis, const Vector3d& reference) {
  const Vector3d e = axis.normalized();
  const Vector3d u2 = (reference - reference.dot(e) * e).normalized();
  const Vector3d u1 = e.cross(u2);
  Eigen::Matrix3d f;
  f.col(0) = u1;
  f.col(1) = u2;
  f.col(2) = e;
  return f;
}

Limb makeLimb(const Vector3d& a, const Vector3d& b, const Vector3d& reference, double cap0,
              double cap1, std::vector<Station> stations, BodyPart part) {
  Limb l;
  l.origin = a;
  l.length = (b - a).norm();
  l.frame = limbFrame(b - a, reference);
  l.cap0 = cap0;
  l.cap1 = cap1;
  l.stations = std::move(stations);
  l.part = part;
  return l;
}

/// @brief The mirror image (x -> -x) of a left limb, with the right side's part label.
Limb mirrored(const Limb& l, BodyPart part) {
  Limb m = l;
  m.origin.x() = -m.origin.x();
  m.frame.row(0) = -m.frame.row(0);
  m.part = part;
  return m;
}

void scaleLimb(Limb& l, double s) {
  l.origin *= s;
  l.length *= s;
  l.cap0 *= s;
  l.cap1 *= s;
  for (Station& st : l.stations) {
    st.r1 *= s, st.r2 *= s, st.o1 *= s, st.o2 *= s;
  }
}

void scaleRadii(Limb& l, double f1, double f2) {
  for (Station& st : l.stations) st.r1 *= f1, st.r2 *= f2;
}

}  // namespace

// ---- Limb --------------------------------------------------------------------------

void Limb::finalize() {
  if (stations.size() < 2 || stations.front().t != 0.0 || stations.back().t != 1.0) {
    throw std::logic_error("default body: limb stations must span t = 0 .. 1");
  }
  const std::size_t n = stations.size();
  std::vector<double> t(n), v(n), m;
  for (std::size_t k = 0; k < n; ++k) t[k] = stations[k].t;
  slopes.assign(n, Station{});
  double Station::*channels[4] = {&Station::r1, &Station::r2, &Station::o1, &Station::o2};
  for (auto ch : channels) {
    for (std::size_t k = 0; k < n; ++k) v[k] = stations[k].*ch;
    monotoneSlopes(t, v, m);
    for (std::size_t k = 0; k < n; ++k) slopes[k].*ch = m[k];
  }
  boxMin = Vector3d::Constant(INFINITY);
  boxMax = Vector3d::Constant(-INFINITY);
  auto addEllipse = [&](const Station& s, double qz) {
    const Vector3d c = origin + frame * Vector3d(s.o1, s.o2, qz);
    Vector3d ext;
    for (int i = 0; i < 3; ++i) ext[i] = std::hypot(s.r1 * frame(i, 0), s.r2 * frame(i, 1));
    boxMin = boxMin.cwiseMin(c - ext);
    boxMax = boxMax.cwiseMax(c + ext);
  };
  for (const Station& s : stations) addEllipse(s, s.t * length);
  addEllipse(stations.front(), -cap0);
  addEllipse(stations.back(), length + cap1);
}

void Limb::profile(double t, Station& value, Station& derivative) const {
  const bool inside = t >= 0.0 && t <= 1.0;
  t = std::clamp(t, 0.0, 1.0);
  const std::size_t k = stationInterval(stations, t);
  const Station &p0 = stations[k], &p1 = stations[k + 1];
  const Station &m0 = slopes[k], &m1 = slopes[k + 1];
  const double h = p1.t - p0.t, s = (t - p0.t) / h;
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
               h11 = s3 - s2;
  const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s,
               d11 = 3 * s2 - 2 * s;
  double Station::*channels[4] = {&Station::r1, &Station::r2, &Station::o1, &Station::o2};
  value.t = t;
  derivative.t = 0.0;
  for (auto ch : channels) {
    value.*ch = h00 * (p0.*ch) + h10 * h * (m0.*ch) + h01 * (p1.*ch) + h11 * h * (m1.*ch);
    derivative.*ch =
        inside ? (d00 * (p0.*ch) + d10 * h * (m0.*ch) + d01 * (p1.*ch) + d11 * h * (m1.*ch)) / h
               : 0.0;
  }
}

double Limb::distance(const Vector3d& p) const {
  const Vector3d q = frame.transpose() * (p - origin);
  const double t = q.z() / length;
  Station v, dv;
  profile(t, v, dv);
  const double X = (q.x() - v.o1) / v.r1, Y = (q.y() - v.o2) / v.r2;
  double E = 0.0, dE = 0.0;
  if (t < 0.0) {
    E = (q.z() / cap0) * (q.z() / cap0);
    dE = 2.0 * q.z() / (cap0 * cap0);
  } else if (t > 1.0) {
    const double z = q.z() - length;
    E = (z / cap1) * (z / cap1);
    dE = 2.0 * z / (cap1 * cap1);
  }
  const double S = X * X + Y * Y + E;
  const double dXdz = (-dv.o1 - X * dv.r1) / (v.r1 * length);
  const double dYdz = (-dv.o2 - Y * dv.r2) / (v.r2 * length);
  const Vector3d gradS(2 * X / v.r1, 2 * Y / v.r2, 2 * X * dXdz + 2 * Y * dYdz + dE);
  const double g = gradS.norm();
  const double rho = std::sqrt(S);
  if (g < 1e-12 || rho < 1e-9) return -std::min(v.r1, v.r2);
  return 2.0 * rho * (rho - 1.0) / g;
}

// ---- the anatomy -------------------------------------------------------------------

Anatomy buildAnatomy(const Eigen::VectorXd& beta) {
  if (beta.size() != 0 && beta.size() != kShapeCount) {
    throw std::invalid_argument("default body: expected 10 shape coefficients");
  }
  auto b = [&](int c) { return beta.size() == 0 ? 0.0 : beta[c]; };
  // Shape factors (one population standard deviation per unit, see DefaultBody.h).
  const double stature = 1.0 + 0.07 / 1.70 * b(0);  // isometric, applied last
  const double fatTorso = 1.0 + 0.07 * b(1), fatLimb = 1.0 + 0.06 * b(1),
               fatNeck = 1.0 + 0.05 * b(1), fatExtremity = 1.0 + 0.015 * b(1);
  const double shoulderDx = 0.010 * b(2);  // half of the biacromial change
  const double hipW = 1.0 + 0.07 * b(3);
  const double chest = 1.0 + 0.067 * b(4);
  const double waist = 1.0 + 0.10 * b(5);
  const double armF = 1.0 + 0.05 * b(6);
  const double legF = 1.0 + 0.035 * b(7);
  const double torsoF = 1.0 + 0.047 * b(8);
  const double headF = 1.0 + 0.035 * b(9);
  auto blend = [](double f, double w) { return 1.0 + w * (f - 1.0); };

  // Mean skeleton (left side), feet on y = 0, facing +z, metres.
  const double kAnkleY = 0.075, kHipY = 0.855, kNeckY = 1.45;
  const Vector3d mPelvis(0, 0.935, 0.0), mHip(0.075, kHipY, 0.0), mKnee(0.09, 0.475, 0.005),
      mAnkle(0.095, kAnkleY, -0.03), mFoot(0.105, 0.02, 0.10), mSpine1(0, 1.05, -0.015),
      mSpine2(0, 1.18, -0.02), mSpine3(0, 1.245, -0.015), mNeck(0, kNeckY, -0.025),
      mCollar(0.07, 1.365, -0.02), mHead(0, 1.545, 0.0), mShoulder(0.175, 1.385, -0.025),
      mElbow(0.43, 1.385, -0.035), mWrist(0.68, 1.385, -0.03), mHand(0.765, 1.38, -0.03);

  // Group maps from the mean to this shape (before the isometric stature scale).
  auto legY = [&](double y) { return y >= kAnkleY ? kAnkleY + (y - kAnkleY) * legF : y; };
  const double hipY = legY(kHipY);
  auto upY = [&](double y) { return hipY + (y - kHipY) * torsoF; };
  auto leg = [&](Vector3d p, double lateral) {
    p.x() *= lateral;
    p.y() = legY(p.y());
    return p;
  };
  auto upper = [&](Vector3d p) {
    p.y() = upY(p.y());
    return p;
  };
  const double neckDy = upY(kNeckY) - kNeckY;
  const Vector3d mChin(0, 1.475, 0.0);
  const Vector3d chin = mChin + Vector3d(0, neckDy, 0);
  auto head = [&](const Vector3d& p) { return Vector3d(chin + headF * (p - mChin)); };
  const Vector3d shoulder(mShoulder.x() + shoulderDx, upY(mShoulder.y()), mShoulder.z());
  const double wristX = shoulder.x() + (mWrist.x() - mShoulder.x()) * armF;
  auto arm = [&](const Vector3d& p) {
    Vector3d q = p + (shoulder - mShoulder);
    q.x() = p.x() <= mWrist.x() ? shoulder.x() + (p.x() - mShoulder.x()) * armF
                                : wristX + (p.x() - mWrist.x());
    return q;
  };
  const double kneeW = blend(hipW, 0.6), ankleW = blend(hipW, 0.4);

  Anatomy an;
  JointPositions& j = an.joints;
  j[kPelvis] = upper(mPelvis);
  j[kLeftHip] = leg(mHip, hipW);
  j[kLeftKnee] = leg(mKnee, kneeW);
  j[kLeftAnkle] = leg(mAnkle, ankleW);
  j[kLeftFoot] = mFoot + (j[kLeftAnkle] - mAnkle);
  j[kSpine1] = upper(mSpine1);
  j[kSpine2] = upper(mSpine2);
  j[kSpine3] = upper(mSpine3);
  j[kNeck] = mNeck + Vector3d(0, neckDy, 0);
  j[kLeftCollar] = upper(mCollar) + Vector3d(0.4 * shoulderDx, 0, 0);
  j[kHead] = head(mHead);
  j[kLeftShoulder] = shoulder;
  j[kLeftElbow] = arm(mElbow);
  j[kLeftWrist] = arm(mWrist);
  j[kLeftHand] = arm(mHand);

  const Vector3d up = Vector3d::UnitY(), fwd = Vector3d::UnitZ();
  std::vector<Limb>& L = an.limbs;

  // 0 torso: hip level to armpit level (both widest, so the zero end slopes of the
  // profile meet the caps without a shelf), crotch cap below, shoulder dome above.
  {
    constexpr int kN = 6;
    const double levels[kN] = {0.87, 0.96, 1.05, 1.15, 1.25, 1.32};
    const double y0 = upY(levels[0]), y1 = upY(levels[kN - 1]);
    Limb t = makeLimb(Vector3d(0, y0, 0), Vector3d(0, y1, 0), fwd, 0.09 * torsoF, 0.15,
                      {{0.0, 0.168, 0.112, 0, -0.018},  // t filled below
                       {0.0, 0.150, 0.102, 0, -0.006},
                       {0.0, 0.132, 0.097, 0, 0.002},
                       {0.0, 0.145, 0.107, 0, 0.008},
                       {0.0, 0.160, 0.121, 0, 0.014},
                       {1.0, 0.166, 0.112, 0, 0.002}},
                      BodyPart::kTorso);
    for (int k = 0; k < kN; ++k) {
      t.stations[k].t = (levels[k] - levels[0]) / (levels[kN - 1] - levels[0]);
    }
    // Shape: hip width, waist, chest, shoulder width, weight.
    const double hipRow[kN] = {1, 0.5, 0, 0, 0, 0}, waistRow[kN] = {0, 0.5, 1, 0.4, 0, 0},
                 chestRow[kN] = {0, 0, 0, 0.4, 1, 0.6}, shoulderRow[kN] = {0, 0, 0, 0, 0.4, 0.8};
    for (int k = 0; k < kN; ++k) {
      Station& s = t.stations[k];
      const double w = blend(waist, waistRow[k]) * blend(chest, chestRow[k]) * fatTorso;
      s.r1 *= blend(hipW, hipRow[k]) * w;
      s.r2 *= w;
      s.r1 += shoulderRow[k] * shoulderDx;
      if (k == 2) s.r1 *= blend(fatTorso, 0.4), s.r2 *= blend(fatTorso, 0.6);  // belly
    }
    L.push_back(t);
  }
  // 1 neck.
  {
    Limb n = makeLimb(
        Vector3d(0, 1.42 + neckDy, -0.022), Vector3d(0, 1.57 + neckDy, -0.008), fwd, 0.03, 0.03,
        {{0.0, 0.058, 0.055, 0, 0}, {0.5, 0.054, 0.055, 0, 0}, {1.0, 0.050, 0.052, 0, 0}},
        BodyPart::kNeck);
    scaleRadii(n, fatNeck, fatNeck);
    L.push_back(n);
  }
  // 2 head: chin to forehead, caps down to the chin and up to the vertex; 3 nose.
  {
    Limb h = makeLimb(head(Vector3d(0, 1.50, 0)), head(Vector3d(0, 1.645, 0)), fwd, 0.025 * headF,
                      0.055 * headF,
                      {{0.0, 0.050, 0.064, 0, 0.026},
                       {(1.55 - 1.50) / 0.145, 0.065, 0.088, 0, 0.012},
                       {(1.61 - 1.50) / 0.145, 0.074, 0.098, 0, 0.004},
                       {1.0, 0.076, 0.097, 0, 0.0}},
                      BodyPart::kHead);
    for (Station& s : h.stations)
      s.r1 *= headF * fatExtremity, s.r2 *= headF * fatExtremity, s.o2 *= headF;
    L.push_back(h);
    Limb nose = makeLimb(head(Vector3d(0, 1.603, 0.085)), head(Vector3d(0, 1.566, 0.104)), up,
                         0.006 * headF, 0.008 * headF,
                         {{0.0, 0.008, 0.007, 0, 0}, {1.0, 0.014, 0.010, 0, 0}}, BodyPart::kHead);
    for (Station& s : nose.stations) s.r1 *= headF, s.r2 *= headF;
    L.push_back(nose);
  }
  // 4, 5 trapezius: the shoulder slope from the neck base to the acromion.
  {
    Limb tr = makeLimb(upper(Vector3d(0.02, 1.445, -0.035)),
                       shoulder + Vector3d(-0.01, 0.02, -0.005), up, 0.02, 0.03,
                       {{0.0, 0.050, 0.035, 0, 0}, {1.0, 0.045, 0.031, 0, 0}}, BodyPart::kTorso);
    scaleRadii(tr, fatTorso, blend(fatTorso, 0.5));
    L.push_back(tr);
    L.push_back(mirrored(tr, BodyPart::kTorso));
  }
  // Left arm: upper arm, forearm, hand (palm down), thumb; then the right arm, the legs.
  std::vector<Limb> leftArm;
  {
    Limb u = makeLimb(j[kLeftShoulder], j[kLeftElbow], up, 0.05, 0.035,
                      {{0.0, 0.052, 0.056, 0, 0.006},
                       {0.25, 0.050, 0.049, 0, 0.002},
                       {0.7, 0.045, 0.042, 0, 0.0},
                       {1.0, 0.040, 0.037, 0, 0.0}},
                      BodyPart::kLeftUpperArm);
    scaleRadii(u, fatLimb, fatLimb);
    leftArm.push_back(u);
    Limb f =
        makeLimb(j[kLeftElbow], j[kLeftWrist], up, 0.03, 0.02,
                 {{0.0, 0.040, 0.036, 0, 0}, {0.25, 0.044, 0.038, 0, 0}, {1.0, 0.030, 0.021, 0, 0}},
                 BodyPart::kLeftForearm);
    scaleRadii(f, fatLimb, fatLimb);
    leftArm.push_back(f);
    Limb h = makeLimb(arm(Vector3d(0.69, 1.385, -0.03)), arm(Vector3d(0.852, 1.382, -0.03)), up,
                      0.015, 0.018,
                      {{0.0, 0.030, 0.019, 0, 0},
                       {0.45, 0.043, 0.0165, 0, 0},
                       {0.75, 0.040, 0.012, 0, -0.002},
                       {1.0, 0.035, 0.010, 0, -0.003}},
                      BodyPart::kLeftHand);
    scaleRadii(h, fatExtremity, fatExtremity);
    leftArm.push_back(h);
    Limb th = makeLimb(arm(Vector3d(0.705, 1.378, 0.0)), arm(Vector3d(0.76, 1.372, 0.048)), up,
                       0.011, 0.011, {{0.0, 0.0125, 0.0115, 0, 0}, {1.0, 0.0105, 0.0095, 0, 0}},
                       BodyPart::kLeftHand);
    scaleRadii(th, fatExtremity, fatExtremity);
    leftArm.push_back(th);
  }
  // Left leg: thigh (top centre lateral of the hip joint, so that the inner thighs stay
  // apart whatever the girth), shin with the calf behind, foot with a flat sole on y = 0.
  std::vector<Limb> leftLeg;
  {
    const double r1Top = 0.075 * fatLimb;
    const double topX = 0.092 * blend(hipW, 0.5) + (r1Top - 0.075);
    Limb th = makeLimb(leg(Vector3d(topX, 0.87, 0.0), 1.0), j[kLeftKnee], fwd, 0.04, 0.04,
                       {{0.0, 0.075, 0.081, 0, 0.0},
                        {0.2, 0.075, 0.080, 0, 0.0},
                        {0.55, 0.066, 0.069, 0, 0.002},
                        {0.85, 0.054, 0.056, 0, 0.004},
                        {1.0, 0.050, 0.052, 0, 0.004}},
                       BodyPart::kLeftThigh);
    scaleRadii(th, fatLimb, fatLimb);
    leftLeg.push_back(th);
    Limb sh = makeLimb(j[kLeftKnee], j[kLeftAnkle], fwd, 0.04, 0.03,
                       {{0.0, 0.048, 0.050, 0, 0.0},
                        {0.25, 0.051, 0.057, 0, -0.012},
                        {0.65, 0.038, 0.040, 0, -0.006},
                        {1.0, 0.030, 0.032, 0, 0.0}},
                       BodyPart::kLeftShin);
    scaleRadii(sh, fatLimb, fatLimb);
    leftLeg.push_back(sh);
    const Vector3d footShift = j[kLeftAnkle] - mAnkle;
    const Vector3d heel(0.095 + footShift.x(), 0.0, -0.06), toe(0.11 + footShift.x(), 0.0, 0.16);
    Limb ft = makeLimb(heel, toe, up, 0.025, 0.015,
                       {{0.0, 0.032, 0.035, 0, 0.035},
                        {0.3, 0.037, 0.045, 0, 0.045},
                        {0.6, 0.045, 0.032, 0, 0.032},
                        {0.8, 0.050, 0.022, 0, 0.022},
                        {1.0, 0.043, 0.015, 0, 0.015}},
                       BodyPart::kLeftFoot);
    for (Station& s : ft.stations) s.r1 *= fatExtremity;  // the sole stays on the floor
    leftLeg.push_back(ft);
  }
  const std::size_t armBase = L.size();
  for (const Limb& l : leftArm) L.push_back(l);
  const BodyPart rightArmParts[4] = {BodyPart::kRightUpperArm, BodyPart::kRightForearm,
                                     BodyPart::kRightHand, BodyPart::kRightHand};
  for (int k = 0; k < 4; ++k) L.push_back(mirrored(leftArm[k], rightArmParts[k]));
  const std::size_t legBase = L.size();
  for (const Limb& l : leftLeg) L.push_back(l);
  const BodyPart rightLegParts[3] = {BodyPart::kRightThigh, BodyPart::kRightShin,
                                     BodyPart::kRightFoot};
  for (int k = 0; k < 3; ++k) L.push_back(mirrored(leftLeg[k], rightLegParts[k]));

  // Right joints mirror the left ones.
  const std::pair<int, int> mirrorPairs[] = {
      {kLeftHip, kRightHip},     {kLeftKnee, kRightKnee},     {kLeftAnkle, kRightAnkle},
      {kLeftFoot, kRightFoot},   {kLeftCollar, kRightCollar}, {kLeftShoulder, kRightShoulder},
      {kLeftElbow, kRightElbow}, {kLeftWrist, kRightWrist},   {kLeftHand, kRightHand}};
  for (const auto& [l, r] : mirrorPairs) j[r] = Vector3d(-j[l].x(), j[l].y(), j[l].z());

  // Blends between adjacent limbs only.
  const int ua = static_cast<int>(armBase), lg = static_cast<int>(legBase);
  an.blends = {{0, 1, 0.03},
               {1, 2, 0.025},
               {2, 3, 0.008},
               {0, 4, 0.03},
               {1, 4, 0.03},
               {4, ua, 0.025},
               {0, 5, 0.03},
               {1, 5, 0.03},
               {5, ua + 4, 0.025},
               {0, ua, 0.025},
               {ua, ua + 1, 0.02},
               {ua + 1, ua + 2, 0.015},
               {ua + 2, ua + 3, 0.008},
               {0, ua + 4, 0.025},
               {ua + 4, ua + 5, 0.02},
               {ua + 5, ua + 6, 0.015},
               {ua + 6, ua + 7, 0.008},
               {0, lg, 0.03},
               {lg, lg + 1, 0.03},
               {lg + 1, lg + 2, 0.025},
               {0, lg + 3, 0.03},
               {lg + 3, lg + 4, 0.03},
               {lg + 4, lg + 5, 0.025}};

  // Isometric stature scale about the floor point under the body.
  for (Vector3d& p : j) p *= stature;
  for (Limb& l : L) {
    scaleLimb(l, stature);
    l.finalize();
  }
  an.margin = 0.05 * stature;
  if (L.size() > kMaxLimbs) throw std::logic_error("default body: too many limbs");
  return an;
}

double bodyDistance(const Anatomy& an, const Vector3d& p, int* owner) {
  const std::size_t n = an.limbs.size();
  double d[kMaxLimbs];
  double best = kFar;
  int bestLimb = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const Limb& l = an.limbs[i];
    const bool near = (p.array() >= l.boxMin.array() - an.margin).all() &&
                      (p.array() <= l.boxMax.array() + an.margin).all();
    d[i] = near ? l.distance(p) : kFar;
    if (d[i] < best) best = d[i], bestLimb = static_cast<int>(i);
  }
  if (owner) *owner = bestLimb;
  double out = kFar;
  for (const BlendPair& bp : an.blends) out = std::min(out, smoothMin(d[bp.a], d[bp.b], bp.k));
  return out;
}

Vector3d bodyGradient(const Anatomy& an, const Vector3d& p, double h) {
  Vector3d g;
  for (int i = 0; i < 3; ++i) {
    Vector3d a = p, b = p;
    a[i] += h;
    b[i] -= h;
    g[i] = (bodyDistance(an, a) - bodyDistance(an, b)) / (2 * h);
  }
  return g;
}

Vector3d mapPoint(const Limb& from, const Limb& to, const Vector3d& p) {
  const Vector3d q = from.frame.transpose() * (p - from.origin);
  const double t = q.z() / from.length;
  double tTo, qz;
  if (t < 0.0) {
    tTo = 0.0;
    qz = q.z() * to.cap0 / from.cap0;
  } else if (t > 1.0) {
    tTo = 1.0;
    qz = to.length + (q.z() - from.length) * to.cap1 / from.cap1;
  } else {
    const std::size_t k = stationInterval(from.stations, t);
    const double phi = (t - from.stations[k].t) / (from.stations[k + 1].t - from.stations[k].t);
    tTo = to.stations[k].t + phi * (to.stations[k + 1].t - to.stations[k].t);
    qz = tTo * to.length;
  }
  Station a, da, b, db;
  from.profile(t, a, da);
  to.profile(tTo, b, db);
  const double X = (q.x() - a.o1) / a.r1, Y = (q.y() - a.o2) / a.r2;
  const Vector3d qTo(b.o1 + X * b.r1, b.o2 + Y * b.r2, qz);
  return to.origin + to.frame * qTo;
}

}  // namespace simulcap::default_body
