#include "body/BodyModelIO.h"

#include "body/Skinning.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "BodyModelIO.cpp reads and writes little-endian blocks by memcpy: port it first"
#endif

namespace simulcap {

namespace {

constexpr char kMagic[8] = {'S', 'C', 'B', 'O', 'D', 'Y', '\n', '\0'};
constexpr int kBodyFormatVersion = 1;
constexpr int kPoseFormatVersion = 1;
constexpr std::size_t kAlign = 16;
constexpr std::size_t kPreamble = 16;  // magic + header length
constexpr int kPoseValues = 3 * kJointCount + 3;

std::size_t alignUp(std::size_t x) { return (x + kAlign - 1) / kAlign * kAlign; }

/// @brief Non-negative integer field (sizes, offsets) or InputError naming the key.
std::int64_t integerField(const OrderedJson& obj, const char* key,
                          const std::filesystem::path& path) {
  if (!obj.is_object() || !obj.contains(key)) {
    throw InputError(path, std::string("missing field \"") + key + "\"");
  }
  const OrderedJson& v = obj.at(key);
  if (!v.is_number_integer() || v.get<std::int64_t>() < 0) {
    throw InputError(path, std::string("field \"") + key + "\" must be a non-negative integer");
  }
  return v.get<std::int64_t>();
}

template <class T>
const char* dtypeName();
template <>
const char* dtypeName<float>() {
  return "float32";
}
template <>
const char* dtypeName<std::int32_t>() {
  return "int32";
}
template <>
const char* dtypeName<std::uint8_t>() {
  return "uint8";
}

/// @brief Collects the data blocks and the header entries that describe them.
class BlockWriter {
 public:
  template <class T>
  void add(const char* name, const std::vector<T>& values, std::vector<std::int64_t> shape) {
    const std::size_t offset = alignUp(data_.size());
    const std::size_t bytes = values.size() * sizeof(T);
    data_.resize(offset + bytes, '\0');
    if (bytes > 0) std::memcpy(data_.data() + offset, values.data(), bytes);
    OrderedJson entry;
    entry["dtype"] = dtypeName<T>();
    entry["shape"] = shape;
    entry["offset"] = offset;
    entry["bytes"] = bytes;
    blocks_[name] = entry;
  }
  const OrderedJson& blocks() const { return blocks_; }
  const std::string& data() const { return data_; }

 private:
  OrderedJson blocks_ = OrderedJson::object();
  std::string data_;
};

/// @brief Reads blocks described by the header out of the data section, checking dtype,
/// shape and byte range; errors name the file and the block.
class BlockReader {
 public:
  BlockReader(const std::filesystem::path& path, const OrderedJson& blocks, const char* data,
              std::size_t size)
      : path_(path), blocks_(blocks), data_(data), size_(size) {}

  template <class T>
  std::vector<T> read(const char* name, const std::vector<std::int64_t>& shape) const {
    const std::string where = std::string("block \"") + name + "\"";
    if (!blocks_.contains(name)) throw InputError(path_, "missing " + where);
    const OrderedJson& entry = blocks_.at(name);
    const std::string dtype = jsonField<std::string>(entry, "dtype", path_);
    if (dtype != dtypeName<T>()) {
      throw InputError(path_, where + " has dtype " + dtype + ", expected " + dtypeName<T>());
    }
    if (!entry.contains("shape") || entry.at("shape") != OrderedJson(shape)) {
      throw InputError(path_, where + " has shape " +
                                  (entry.contains("shape") ? entry.at("shape").dump() : "none") +
                                  ", expected " + OrderedJson(shape).dump());
    }
    std::size_t count = 1;
    for (std::int64_t s : shape) count *= static_cast<std::size_t>(s);
    const std::int64_t offset = integerField(entry, "offset", path_);
    const std::int64_t bytes = integerField(entry, "bytes", path_);
    if (bytes != static_cast<std::int64_t>(count * sizeof(T))) {
      throw InputError(path_, where + " has " + std::to_string(bytes) + " bytes, expected " +
                                  std::to_string(count * sizeof(T)));
    }
    if (static_cast<std::size_t>(offset) + static_cast<std::size_t>(bytes) > size_) {
      throw InputError(path_, where + " lies outside the file (truncated?)");
    }
    std::vector<T> out(count);
    if (count > 0) std::memcpy(out.data(), data_ + offset, count * sizeof(T));
    return out;
  }

 private:
  const std::filesystem::path& path_;
  const OrderedJson& blocks_;
  const char* data_;
  std::size_t size_;
};

OrderedJson jointNamesJson() {
  OrderedJson names = OrderedJson::array();
  for (const char* n : kJointNames) names.push_back(n);
  return names;
}

/// @brief Throws unless @p obj[key] lists SMPL's 24 joint names in order.
void requireJointNames(const OrderedJson& obj, const char* key, const std::filesystem::path& path) {
  if (!obj.contains(key)) throw InputError(path, std::string("missing field \"") + key + "\"");
  const OrderedJson& names = obj.at(key);
  if (!names.is_array() || names.size() != kJointCount) {
    throw InputError(path, std::string("\"") + key + "\" must list the 24 SMPL joint names");
  }
  for (int j = 0; j < kJointCount; ++j) {
    if (!names[j].is_string() || names[j].get<std::string>() != kJointNames[j]) {
      throw InputError(path, std::string(key) + "[" + std::to_string(j) + "] is " +
                                 names[j].dump() + ", expected \"" + kJointNames[j] +
                                 "\" (SMPL's order)");
    }
  }
}

void checkFormat(const OrderedJson& header, const char* format, int version,
                 const std::filesystem::path& path, bool required) {
  if (!header.is_object()) throw InputError(path, "header is not a JSON object");
  if (required || header.contains("format")) {
    const std::string f = jsonField<std::string>(header, "format", path);
    if (f != format) {
      throw InputError(path, "format is \"" + f + "\", expected \"" + format + "\"");
    }
  }
  if (required || header.contains("version")) {
    const int v = jsonField<int>(header, "version", path);
    if (v < 1 || v > version) {
      throw InputError(path, "format version " + std::to_string(v) + " is not supported (this " +
                                 "reader knows 1.." + std::to_string(version) + ")");
    }
  }
}

}  // namespace

void writeBodyModel(const std::filesystem::path& path, const BodyModel& model) {
  const std::string problem = validateBodyModel(model);
  if (!problem.empty()) throw std::invalid_argument("writeBodyModel: " + problem);
  const std::size_t n = model.templateVertices.size();
  const std::size_t m = model.faces.size();
  const int shapes = model.shapeCount();

  BlockWriter blocks;
  {
    std::vector<float> v(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) v[3 * i + c] = model.templateVertices[i][c];
    }
    blocks.add("template_vertices", v, {static_cast<std::int64_t>(n), 3});
  }
  {
    std::vector<std::int32_t> f(3 * m);
    for (std::size_t i = 0; i < m; ++i) {
      for (int c = 0; c < 3; ++c) f[3 * i + c] = model.faces[i][c];
    }
    blocks.add("faces", f, {static_cast<std::int64_t>(m), 3});
  }
  {
    // Column-major 3n x S is exactly [S][n][3] row-major.
    std::vector<float> d(3 * n * shapes);
    if (!d.empty()) std::memcpy(d.data(), model.shapeDirs.data(), d.size() * sizeof(float));
    blocks.add("shape_dirs", d, {shapes, static_cast<std::int64_t>(n), 3});
  }
  {
    std::vector<std::int32_t> offsets(kJointCount + 1, 0), vertices;
    std::vector<float> weights;
    for (int j = 0; j < kJointCount; ++j) {
      for (const auto& [v, w] : model.jointRegressor[j]) {
        vertices.push_back(v);
        weights.push_back(w);
      }
      offsets[j + 1] = static_cast<std::int32_t>(vertices.size());
    }
    const auto nnz = static_cast<std::int64_t>(vertices.size());
    blocks.add("regressor_offsets", offsets, {kJointCount + 1});
    blocks.add("regressor_vertices", vertices, {nnz});
    blocks.add("regressor_weights", weights, {nnz});
  }
  {
    std::vector<std::uint8_t> joints(kMaxInfluences * n);
    std::vector<float> weights(kMaxInfluences * n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int s = 0; s < kMaxInfluences; ++s) {
        joints[kMaxInfluences * i + s] = static_cast<std::uint8_t>(model.skinJoints[i][s]);
        weights[kMaxInfluences * i + s] = model.skinWeights[i][s];
      }
    }
    blocks.add("skin_joints", joints, {static_cast<std::int64_t>(n), kMaxInfluences});
    blocks.add("skin_weights", weights, {static_cast<std::int64_t>(n), kMaxInfluences});
  }
  {
    std::vector<std::uint8_t> labels(n);
    for (std::size_t i = 0; i < n; ++i) labels[i] = static_cast<std::uint8_t>(model.partLabels[i]);
    blocks.add("part_labels", labels, {static_cast<std::int64_t>(n)});
  }

  OrderedJson header;
  header["format"] = "simulcap-body";
  header["version"] = kBodyFormatVersion;
  header["name"] = model.name;
  header["vertex_count"] = n;
  header["face_count"] = m;
  header["shape_count"] = shapes;
  header["shape_names"] = model.shapeNames;
  header["joint_names"] = jointNamesJson();
  header["joint_parents"] = kJointParents;
  OrderedJson parts = OrderedJson::array();
  for (const char* p : kBodyPartNames) parts.push_back(p);
  header["part_names"] = parts;
  header["max_influences"] = kMaxInfluences;
  header["blocks"] = blocks.blocks();

  std::string headerText = header.dump();
  headerText.resize(alignUp(kPreamble + headerText.size()) - kPreamble, ' ');
  const std::uint64_t headerLength = headerText.size();

  writeFileAtomic(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(kMagic, sizeof(kMagic));
    out.write(reinterpret_cast<const char*>(&headerLength), sizeof(headerLength));
    out.write(headerText.data(), static_cast<std::streamsize>(headerText.size()));
    out.write(blocks.data().data(), static_cast<std::streamsize>(blocks.data().size()));
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  });
}

BodyModel readBodyModel(const std::filesystem::path& path) {
  const std::string bytes = readTextFile(path);
  if (bytes.size() < kPreamble || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw InputError(path, "not a .body file (missing the \"SCBODY\" magic)");
  }
  std::uint64_t headerLength = 0;
  std::memcpy(&headerLength, bytes.data() + sizeof(kMagic), sizeof(headerLength));
  if (headerLength > bytes.size() - kPreamble) {
    throw InputError(
        path, "header length " + std::to_string(headerLength) + " exceeds the file (truncated?)");
  }
  OrderedJson header;
  try {
    header =
        OrderedJson::parse(bytes.begin() + kPreamble,
                           bytes.begin() + kPreamble + static_cast<std::ptrdiff_t>(headerLength));
  } catch (const nlohmann::json::parse_error&) {
    throw InputError(path, "header is not valid JSON");
  }
  checkFormat(header, "simulcap-body", kBodyFormatVersion, path, true);

  const auto n = integerField(header, "vertex_count", path);
  const auto m = integerField(header, "face_count", path);
  const auto shapes = integerField(header, "shape_count", path);
  if (n == 0) throw InputError(path, "vertex_count is 0");
  // Bound the counts by the file size before any allocation (a corrupt header must not
  // request terabytes).
  const auto fileFloats = static_cast<std::int64_t>(bytes.size() / sizeof(float));
  if (n > fileFloats / 3 || m > fileFloats / 3 || (shapes > 0 && shapes > fileFloats / (3 * n))) {
    throw InputError(path, "vertex_count, face_count or shape_count exceed the file (truncated?)");
  }
  if (jsonField<int>(header, "max_influences", path) != kMaxInfluences) {
    throw InputError(path, "max_influences must be " + std::to_string(kMaxInfluences));
  }
  requireJointNames(header, "joint_names", path);
  if (!header.contains("joint_parents") ||
      header.at("joint_parents") != OrderedJson(kJointParents)) {
    throw InputError(path, "joint_parents is not SMPL's kinematic tree");
  }

  BodyModel model;
  model.name = jsonField<std::string>(header, "name", path);
  if (!header.contains("shape_names") || !header.at("shape_names").is_array() ||
      header.at("shape_names").size() != static_cast<std::size_t>(shapes)) {
    throw InputError(path, "shape_names must list " + std::to_string(shapes) + " names");
  }
  for (const auto& s : header.at("shape_names")) {
    if (!s.is_string()) throw InputError(path, "shape_names must be strings");
    model.shapeNames.push_back(s.get<std::string>());
  }

  // Part labels are stored as indices into the file's part_names, mapped by name here.
  std::vector<BodyPart> partOfFileIndex;
  if (!header.contains("part_names") || !header.at("part_names").is_array()) {
    throw InputError(path, "missing field \"part_names\"");
  }
  for (const auto& p : header.at("part_names")) {
    int found = -1;
    for (int k = 0; k < static_cast<int>(BodyPart::kCount); ++k) {
      if (p.is_string() && p.get<std::string>() == kBodyPartNames[k]) found = k;
    }
    if (found < 0) throw InputError(path, "part_names: unknown body part " + p.dump());
    partOfFileIndex.push_back(static_cast<BodyPart>(found));
  }

  if (!header.contains("blocks") || !header.at("blocks").is_object()) {
    throw InputError(path, "missing field \"blocks\"");
  }
  const std::size_t dataStart = kPreamble + headerLength;
  const BlockReader blocks(path, header.at("blocks"), bytes.data() + dataStart,
                           bytes.size() - dataStart);

  const auto v = blocks.read<float>("template_vertices", {n, 3});
  model.templateVertices.resize(n);
  for (std::int64_t i = 0; i < n; ++i)
    model.templateVertices[i] = Vec3f(v[3 * i], v[3 * i + 1], v[3 * i + 2]);

  const auto f = blocks.read<std::int32_t>("faces", {m, 3});
  model.faces.resize(m);
  for (std::int64_t i = 0; i < m; ++i) model.faces[i] = Vec3i(f[3 * i], f[3 * i + 1], f[3 * i + 2]);

  const auto d = blocks.read<float>("shape_dirs", {shapes, n, 3});
  model.shapeDirs = Eigen::Map<const Eigen::MatrixXf>(d.data(), 3 * n, shapes);

  const auto offsets = blocks.read<std::int32_t>("regressor_offsets", {kJointCount + 1});
  if (offsets[0] != 0) throw InputError(path, "regressor_offsets must start at 0");
  for (int j = 0; j < kJointCount; ++j) {
    if (offsets[j + 1] < offsets[j]) {
      throw InputError(path, std::string("regressor_offsets decrease at joint ") + kJointNames[j]);
    }
  }
  const std::int64_t nnz = offsets[kJointCount];
  const auto rv = blocks.read<std::int32_t>("regressor_vertices", {nnz});
  const auto rw = blocks.read<float>("regressor_weights", {nnz});
  for (int j = 0; j < kJointCount; ++j) {
    for (std::int32_t e = offsets[j]; e < offsets[j + 1]; ++e)
      model.jointRegressor[j].emplace_back(rv[e], rw[e]);
  }

  const auto sj = blocks.read<std::uint8_t>("skin_joints", {n, kMaxInfluences});
  const auto sw = blocks.read<float>("skin_weights", {n, kMaxInfluences});
  model.skinJoints.resize(n);
  model.skinWeights.resize(n);
  for (std::int64_t i = 0; i < n; ++i) {
    for (int s = 0; s < kMaxInfluences; ++s) {
      model.skinJoints[i][s] = sj[kMaxInfluences * i + s];
      model.skinWeights[i][s] = sw[kMaxInfluences * i + s];
    }
  }

  const auto labels = blocks.read<std::uint8_t>("part_labels", {n});
  model.partLabels.resize(n);
  for (std::int64_t i = 0; i < n; ++i) {
    if (labels[i] >= partOfFileIndex.size()) {
      throw InputError(path, "vertex " + std::to_string(i) + ": part label " +
                                 std::to_string(labels[i]) + " of " +
                                 std::to_string(partOfFileIndex.size()));
    }
    model.partLabels[i] = partOfFileIndex[labels[i]];
  }

  const std::string problem = validateBodyModel(model);
  if (!problem.empty()) throw InputError(path, problem);
  return model;
}

PoseSequence readPoseSequence(const std::filesystem::path& path) {
  const OrderedJson json = readJsonFile(path);
  checkFormat(json, "simulcap-poses", kPoseFormatVersion, path, false);
  PoseSequence seq;
  seq.fps = jsonField<double>(json, "fps", path);
  if (!(seq.fps > 0.0)) throw InputError(path, "fps must be > 0");
  if (json.contains("source")) seq.source = jsonField<std::string>(json, "source", path);
  seq.firstFrame = jsonFirstFrame(json, path);
  requireJointNames(json, "joint_names", path);
  if (json.contains("rest_joints")) {
    const OrderedJson& r = json.at("rest_joints");
    if (!r.is_array() || r.size() != kJointCount) {
      throw InputError(path, "\"rest_joints\" must hold the 24 rest joints, [x, y, z] each");
    }
    JointPositions rest;
    for (int k = 0; k < kJointCount; ++k) {
      const OrderedJson& p = r[k];
      bool ok = p.is_array() && p.size() == 3;
      for (int c = 0; ok && c < 3; ++c) {
        ok = p[c].is_number() && std::isfinite(p[c].get<double>());
        if (ok) rest[k][c] = p[c].get<double>();
      }
      if (!ok) {
        throw InputError(path, "\"rest_joints\"[" + std::to_string(k) +
                                   "] must be 3 finite numbers");
      }
    }
    seq.restJoints = rest;
  }
  if (!json.contains("frames") || !json.at("frames").is_array()) {
    throw InputError(path, "missing array \"frames\"");
  }
  const OrderedJson& frames = json.at("frames");
  seq.frames.reserve(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const OrderedJson& frame = frames[f];
    const std::string where = "frame " + std::to_string(f);
    if (!frame.is_array()) throw InputError(path, where + " is not an array");
    if (frame.size() != kPoseValues) {
      throw InputError(path, where + " has " + std::to_string(frame.size()) +
                                 " numbers, expected 75 (72 axis-angle + 3 translation)");
    }
    Eigen::Matrix<double, 75, 1> v;
    for (int k = 0; k < kPoseValues; ++k) {
      if (!frame[k].is_number() || !std::isfinite(frame[k].get<double>())) {
        throw InputError(path, where + ", value " + std::to_string(k) + " is not a finite number");
      }
      v[k] = frame[k].get<double>();
    }
    seq.frames.push_back(BodyPose::fromVector(v));
  }
  return seq;
}

void writePoseSequence(const std::filesystem::path& path, const PoseSequence& sequence) {
  if (!(sequence.fps > 0.0) || !std::isfinite(sequence.fps)) {
    throw std::invalid_argument("writePoseSequence: fps must be finite and > 0");
  }
  if (sequence.firstFrame < 0) {
    throw std::invalid_argument("writePoseSequence: firstFrame must be >= 0");
  }
  std::string text = "{\n";
  text += "  \"format\": \"simulcap-poses\",\n";
  text += "  \"version\": " + std::to_string(kPoseFormatVersion) + ",\n";
  text += "  \"fps\": " + OrderedJson(sequence.fps).dump() + ",\n";
  text += "  \"source\": " + OrderedJson(sequence.source).dump() + ",\n";
  text += "  \"first_frame\": " + std::to_string(sequence.firstFrame) + ",\n";
  text += "  \"joint_names\": " + jointNamesJson().dump() + ",\n";
  if (sequence.restJoints) {
    text += "  \"rest_joints\": [";
    for (int k = 0; k < kJointCount; ++k) {
      const Eigen::Vector3d& p = (*sequence.restJoints)[k];
      if (!p.allFinite()) throw std::invalid_argument("writePoseSequence: rest joint not finite");
      text += (k ? ", [" : "[") + OrderedJson(p.x()).dump() + ", " + OrderedJson(p.y()).dump() +
              ", " + OrderedJson(p.z()).dump() + "]";
    }
    text += "],\n";
  }
  text += "  \"frames\": [";
  for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
    const Eigen::Matrix<double, 75, 1> v = sequence.frames[f].toVector();
    if (!v.allFinite()) {
      throw std::invalid_argument("writePoseSequence: frame " + std::to_string(f) +
                                  " is not finite");
    }
    text += f == 0 ? "\n    [" : ",\n    [";
    for (int k = 0; k < kPoseValues; ++k) {
      if (k > 0) text += ", ";
      text += OrderedJson(v[k]).dump();
    }
    text += "]";
  }
  text += sequence.frames.empty() ? "]\n}\n" : "\n  ]\n}\n";
  writeTextAtomic(path, text);
}

void requirePosesMatchBody(const PoseSequence& poses, const JointPositions& bodyRestJoints,
                           const std::filesystem::path& posesFile,
                           const std::filesystem::path& bodyFile, double toleranceM) {
  if (!poses.restJoints) return;
  for (int k = 0; k < kJointCount; ++k) {
    const double d = ((*poses.restJoints)[k] - bodyRestJoints[k]).norm();
    if (!(d <= toleranceM)) {
      throw InputError(posesFile,
                       "made for another body: rest joint " + std::string(kJointNames[k]) +
                           " lies " + std::to_string(d * 1e3) + " mm from that of " +
                           bodyFile.string() + " (tolerance " + std::to_string(toleranceM * 1e3) +
                           " mm); give the body file the poses belong to");
    }
  }
}

JointPositions bodyRestJoints(const BodyModel& model, const Eigen::VectorXd& beta) {
  const SkinningModel skin = SkinningModel::prepare(model);
  SkinningWorkspace ws(skin);
  shapeBody(skin, beta, ws);
  return ws.restJoints;
}

BodyModel bodyAtShape(const BodyModel& model, const Eigen::VectorXd& beta) {
  if (beta.size() == 0 || beta.isZero(0.0)) return model;
  if (beta.size() != model.shapeCount()) {
    throw std::invalid_argument("bodyAtShape: " + std::to_string(beta.size()) + " coefficients for " +
                                std::to_string(model.shapeCount()) + " shape directions");
  }
  BodyModel out = model;
  const Eigen::VectorXf d = model.shapeDirs * beta.cast<float>();
  for (int i = 0; i < model.vertexCount(); ++i) out.templateVertices[i] += d.segment<3>(3 * i);
  out.shapeDirs.setZero();
  out.name = model.name + "-fitted";
  return out;
}

}  // namespace simulcap
