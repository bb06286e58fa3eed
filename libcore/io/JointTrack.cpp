#include "io/JointTrack.h"

#include <cmath>
#include <set>
#include <stdexcept>

#include "base/Error.h"
#include "base/Json.h"

namespace simulcap {

namespace fs = std::filesystem;

JointTrack readJointTrack(const fs::path& file, int sequenceFrames) {
  const OrderedJson j = readJsonFile(file);
  JointTrack track;
  std::vector<std::string>* names = &track.names;
  if (!j.is_object()) throw InputError(file, "must hold a JSON object {\"names\", \"frames\"}");
  if (!j.contains("names") || !j["names"].is_array()) {
    throw InputError(file, "missing field \"names\" (an array of the 24 SMPL joint names)");
  }
  names->clear();
  for (const auto& n : j["names"]) {
    if (!n.is_string()) throw InputError(file, "\"names\" must hold strings");
    names->push_back(n.get<std::string>());
  }
  if (names->size() != 24) {
    throw InputError(
        file, "\"names\" must list the 24 SMPL joints, found " + std::to_string(names->size()));
  }
  std::set<std::string> unique(names->begin(), names->end());
  if (unique.size() != names->size() || unique.count("")) {
    throw InputError(file, "\"names\" must be 24 distinct non-empty names");
  }
  if (!j.contains("frames") || !j["frames"].is_array()) {
    throw InputError(file, "missing field \"frames\" (an array with one entry per frame)");
  }
  const OrderedJson& fr = j["frames"];
  track.firstFrame = jsonFirstFrame(j, file);
  const int frames = static_cast<int>(fr.size());
  if (sequenceFrames >= 0 && static_cast<long long>(track.firstFrame) + frames > sequenceFrames) {
    throw InputError(file, "first_frame " + std::to_string(track.firstFrame) + " and " +
                               std::to_string(frames) + " entries go past the sequence's " +
                               std::to_string(sequenceFrames) + " frames");
  }
  std::vector<std::array<Eigen::Vector3d, 24>>& out = track.frames;
  out.resize(frames);
  for (int f = 0; f < frames; ++f) {
    const std::string where = "frames[" + std::to_string(f) + "]";
    if (!fr[f].is_array() || fr[f].size() != 24) {
      throw InputError(file, where + " must hold 24 joints");
    }
    for (int k = 0; k < 24; ++k) {
      const OrderedJson& p = fr[f][k];
      bool ok = p.is_array() && p.size() == 3;
      for (int c = 0; ok && c < 3; ++c) {
        ok = p[c].is_number() && std::isfinite(p[c].get<double>());
        if (ok) out[f][k][c] = p[c].get<double>();
      }
      if (!ok) {
        throw InputError(file, where + "[" + std::to_string(k) +
                                   "] must be [x, y, z] with three finite numbers");
      }
    }
  }
  return track;
}

std::string jointTrackText(const JointTrack& track) {
  if (track.names.size() != 24) throw std::invalid_argument("jointTrackText: need 24 joint names");
  if (track.firstFrame < 0) throw std::invalid_argument("jointTrackText: first frame < 0");
  OrderedJson j;
  j["names"] = track.names;
  j["first_frame"] = track.firstFrame;
  OrderedJson rows = OrderedJson::array();
  for (const auto& f : track.frames) {
    OrderedJson row = OrderedJson::array();
    for (const auto& p : f) row.push_back({p.x(), p.y(), p.z()});
    rows.push_back(std::move(row));
  }
  j["frames"] = std::move(rows);
  return j.dump() + "\n";
}

}  // namespace simulcap
