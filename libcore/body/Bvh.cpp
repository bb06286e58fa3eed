#include "body/Bvh.h"

#include <array>
#include <charconv>
#include <cmath>
#include <string_view>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Log.h"

namespace simulcap {

namespace {

constexpr std::array<const char*, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                      "Xrotation", "Yrotation", "Zrotation"};

bool equalsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }
bool isBreak(char c) { return c == '\n' || c == '\r'; }

std::string lineText(int line) { return "line " + std::to_string(line); }

/// Tokens separated by blanks, with line numbers; LF, CRLF and CR each end one line.
class Lexer {
 public:
  Lexer(const std::string& text, const std::filesystem::path& source)
      : s_(text), source_(source) {}

  int line() const { return line_; }
  const std::filesystem::path& source() const { return source_; }

  [[noreturn]] void fail(int line, const std::string& problem) const {
    throw InputError(source_, lineText(line) + ": " + problem);
  }

  /// Next token on the current line; false (and nothing consumed) at a line end or EOF.
  bool tokenOnLine(std::string_view& tok) {
    while (pos_ < s_.size() && isBlank(s_[pos_])) ++pos_;
    if (pos_ >= s_.size() || isBreak(s_[pos_])) return false;
    const size_t start = pos_;
    while (pos_ < s_.size() && !isBlank(s_[pos_]) && !isBreak(s_[pos_])) ++pos_;
    tok = std::string_view(s_).substr(start, pos_ - start);
    return true;
  }

  /// Consumes the rest of the current line and its line break.
  void endLine() {
    while (pos_ < s_.size() && !isBreak(s_[pos_])) ++pos_;
    if (pos_ < s_.size()) {
      if (s_[pos_] == '\r' && pos_ + 1 < s_.size() && s_[pos_ + 1] == '\n') ++pos_;
      ++pos_;
      ++line_;
    }
  }

  /// Next token, crossing line breaks; false at EOF. @p tokLine gets its line.
  bool token(std::string_view& tok, int& tokLine) {
    for (;;) {
      if (tokenOnLine(tok)) {
        tokLine = line_;
        return true;
      }
      if (pos_ >= s_.size()) return false;
      endLine();
    }
  }

  /// The rest of the current line (trimmed), consuming it and its line break.
  std::string_view restOfLine() {
    while (pos_ < s_.size() && isBlank(s_[pos_])) ++pos_;
    const size_t start = pos_;
    while (pos_ < s_.size() && !isBreak(s_[pos_])) ++pos_;
    size_t end = pos_;
    while (end > start && isBlank(s_[end - 1])) --end;
    endLine();
    return std::string_view(s_).substr(start, end - start);
  }

  bool atEnd() const { return pos_ >= s_.size(); }

  /// Parses one number; malformed or non-finite numbers fail with the line.
  double number(std::string_view tok, int line) const {
    std::string_view t = tok;
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    double v = 0.0;
    const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size()) {
      fail(line, "malformed number '" + std::string(tok) + "'");
    }
    if (!std::isfinite(v)) fail(line, "non-finite number '" + std::string(tok) + "'");
    return v;
  }

  /// Parses the values of one frame line directly from the text (fast path), appending
  /// to @p out; returns the count (stops at the line end).
  int frameValues(std::vector<double>& out) {
    int n = 0;
    std::string_view tok;
    while (tokenOnLine(tok)) {
      out.push_back(number(tok, line_));
      ++n;
    }
    return n;
  }

  /// True when the current line holds only blanks.
  bool lineIsBlank() {
    size_t p = pos_;
    while (p < s_.size() && isBlank(s_[p])) ++p;
    return p >= s_.size() || isBreak(s_[p]);
  }

 private:
  const std::string& s_;
  std::filesystem::path source_;
  size_t pos_ = 0;
  int line_ = 1;
};

bool parseChannel(std::string_view tok, BvhChannel& channel) {
  for (size_t i = 0; i < kChannelNames.size(); ++i) {
    if (equalsNoCase(tok, kChannelNames[i])) {
      channel = static_cast<BvhChannel>(i);
      return true;
    }
  }
  return false;
}

bool parseCount(std::string_view tok, int& n) {
  const auto res = std::from_chars(tok.data(), tok.data() + tok.size(), n);
  return res.ec == std::errc() && res.ptr == tok.data() + tok.size() && n >= 0;
}

/// Splits "Label: value" (the label's inner blanks normalised to one space).
bool splitHeader(std::string_view text, std::string& label, std::string_view& value) {
  const size_t colon = text.find(':');
  if (colon == std::string_view::npos) return false;
  label.clear();
  bool blank = false;
  for (char c : text.substr(0, colon)) {
    if (isBlank(c)) {
      blank = !label.empty();
      continue;
    }
    if (blank) label.push_back(' ');
    blank = false;
    label.push_back(c);
  }
  value = text.substr(colon + 1);
  while (!value.empty() && isBlank(value.front())) value.remove_prefix(1);
  return true;
}

/// Reads a joint name: the rest of the keyword's line without a trailing "{"; returns
/// whether that "{" was present.
bool jointName(Lexer& lex, int line, const char* keyword, std::string& name) {
  std::string_view rest = lex.restOfLine();
  bool brace = false;
  if (!rest.empty() && rest.back() == '{') {
    brace = true;
    rest.remove_suffix(1);
    while (!rest.empty() && isBlank(rest.back())) rest.remove_suffix(1);
  }
  if (rest.empty()) lex.fail(line, std::string(keyword) + " without a joint name");
  name = std::string(rest);
  return brace;
}

Eigen::Matrix3d axisRotation(int axis, double degrees) {
  const double a = degrees * (M_PI / 180.0);
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d r;
  switch (axis) {
    case 0: r << 1, 0, 0, 0, c, -s, 0, s, c; break;
    case 1: r << c, 0, s, 0, 1, 0, -s, 0, c; break;
    default: r << c, -s, 0, s, c, 0, 0, 0, 1; break;
  }
  return r;
}

void appendNumber(std::string& out, double v) {
  char buf[64];
  if (std::fabs(v) < 5e-7) v = 0.0;  // no "-0.000000"
  const auto res = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, 6);
  out.append(buf, res.ptr);
}

}  // namespace

const char* bvhChannelName(BvhChannel channel) {
  return kChannelNames[static_cast<size_t>(channel)];
}

int BvhMotion::findJoint(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].name == name) return static_cast<int>(j);
  }
  return -1;
}

BvhMotion parseBvh(const std::string& text, const std::filesystem::path& source) {
  BvhMotion m;
  m.source = source;
  Lexer lex(text, source);
  std::string_view tok;
  int tokLine = 1;

  if (!lex.token(tok, tokLine) || !equalsNoCase(tok, "HIERARCHY")) {
    lex.fail(tokLine, "expected HIERARCHY at the start of a BVH file");
  }

  // Open joints (indices into m.joints) and whether each has seen its "{".
  std::vector<int> open;
  bool awaitingBrace = false;
  bool motion = false;
  while (!motion) {
    if (!lex.token(tok, tokLine)) {
      if (awaitingBrace) lex.fail(lex.line(), "missing '{' after '" + m.joints.back().name + "'");
      if (!open.empty()) {
        const BvhJoint& j = m.joints[open.back()];
        lex.fail(lex.line(), "unbalanced braces: '" + j.name + "' opened at " +
                                 lineText(j.line) + " is never closed before the end of the file");
      }
      lex.fail(lex.line(), "no MOTION section");
    }
    if (awaitingBrace) {
      if (tok != "{") {
        lex.fail(tokLine, "expected '{' after '" + m.joints.back().name + "', found '" +
                              std::string(tok) + "'");
      }
      awaitingBrace = false;
      continue;
    }
    const bool isRoot = equalsNoCase(tok, "ROOT");
    const bool isJoint = equalsNoCase(tok, "JOINT");
    const bool isEnd = equalsNoCase(tok, "End");
    if (isRoot || isJoint || isEnd) {
      if (isRoot && !open.empty()) lex.fail(tokLine, "ROOT inside another joint (missing '}')");
      if (!isRoot && open.empty()) {
        lex.fail(tokLine, std::string(isJoint ? "JOINT" : "End Site") + " outside any ROOT");
      }
      if (!open.empty() && m.joints[open.back()].endSite) {
        lex.fail(tokLine, "joint inside an End Site (missing '}')");
      }
      BvhJoint j;
      j.parent = open.empty() ? -1 : open.back();
      j.line = tokLine;
      bool brace = false;
      if (isEnd) {
        std::string rest(lex.restOfLine());
        if (!rest.empty() && rest.back() == '{') {
          brace = true;
          rest.pop_back();
          while (!rest.empty() && isBlank(rest.back())) rest.pop_back();
        }
        if (!equalsNoCase(rest, "Site")) lex.fail(tokLine, "expected 'End Site'");
        j.endSite = true;
        j.name = m.joints[j.parent].name + "_End";
      } else {
        brace = jointName(lex, tokLine, isRoot ? "ROOT" : "JOINT", j.name);
      }
      m.joints.push_back(std::move(j));
      open.push_back(static_cast<int>(m.joints.size()) - 1);
      awaitingBrace = !brace;
      continue;
    }
    if (tok == "{") lex.fail(tokLine, "unbalanced braces: '{' without a joint");
    if (tok == "}") {
      if (open.empty()) lex.fail(tokLine, "unbalanced braces: '}' without a matching '{'");
      open.pop_back();
      continue;
    }
    if (equalsNoCase(tok, "OFFSET")) {
      if (open.empty()) lex.fail(tokLine, "OFFSET outside any joint");
      Eigen::Vector3d o;
      for (int i = 0; i < 3; ++i) {
        if (!lex.tokenOnLine(tok)) lex.fail(tokLine, "OFFSET needs 3 numbers");
        o[i] = lex.number(tok, tokLine);
      }
      if (lex.tokenOnLine(tok)) lex.fail(tokLine, "OFFSET has more than 3 numbers");
      m.joints[open.back()].offset = o;
      continue;
    }
    if (equalsNoCase(tok, "CHANNELS")) {
      if (open.empty()) lex.fail(tokLine, "CHANNELS outside any joint");
      BvhJoint& j = m.joints[open.back()];
      if (j.endSite) lex.fail(tokLine, "CHANNELS in an End Site");
      if (!j.channels.empty()) lex.fail(tokLine, "second CHANNELS line for '" + j.name + "'");
      int n = 0;
      if (!lex.tokenOnLine(tok)) lex.fail(tokLine, "missing channel count after CHANNELS");
      if (!parseCount(tok, n)) {
        BvhChannel c;
        if (parseChannel(tok, c)) lex.fail(tokLine, "missing channel count after CHANNELS");
        lex.fail(tokLine, "invalid channel count '" + std::string(tok) + "'");
      }
      j.firstChannel = m.channelCount;
      for (int i = 0; i < n; ++i) {
        if (!lex.tokenOnLine(tok)) {
          lex.fail(tokLine, "CHANNELS declares " + std::to_string(n) + " channels but lists " +
                                std::to_string(i));
        }
        BvhChannel c;
        if (!parseChannel(tok, c)) lex.fail(tokLine, "unknown channel name '" + std::string(tok) + "'");
        j.channels.push_back(c);
      }
      if (lex.tokenOnLine(tok)) {
        BvhChannel c;
        if (!parseChannel(tok, c)) lex.fail(tokLine, "unknown channel name '" + std::string(tok) + "'");
        lex.fail(tokLine, "CHANNELS declares " + std::to_string(n) + " channels but lists more");
      }
      m.channelCount += n;
      continue;
    }
    if (equalsNoCase(tok, "MOTION")) {
      if (!open.empty()) {
        const BvhJoint& j = m.joints[open.back()];
        lex.fail(tokLine, "unbalanced braces: '" + j.name + "' opened at " + lineText(j.line) +
                              " is not closed before MOTION");
      }
      motion = true;
      lex.endLine();
      continue;
    }
    lex.fail(tokLine, "unexpected '" + std::string(tok) + "' in HIERARCHY");
  }
  if (m.joints.empty()) lex.fail(tokLine, "HIERARCHY has no ROOT");

  // MOTION header: "Frames: N" and "Frame Time: dt" (blank lines allowed before them).
  std::string label;
  std::string_view value;
  int framesLine = 0;
  bool haveFrames = false, haveTime = false;
  while (!(haveFrames && haveTime)) {
    while (!lex.atEnd() && lex.lineIsBlank()) lex.endLine();
    if (lex.atEnd()) {
      lex.fail(lex.line(), std::string("truncated MOTION block: missing '") +
                               (haveFrames ? "Frame Time:" : "Frames:") + "'");
    }
    const int line = lex.line();
    const std::string_view header = lex.restOfLine();
    if (!splitHeader(header, label, value)) {
      lex.fail(line, std::string("expected '") + (haveFrames ? "Frame Time:" : "Frames:") +
                         "', found '" + std::string(header) + "'");
    }
    if (!haveFrames && equalsNoCase(label, "Frames")) {
      if (!parseCount(value, m.frameCount)) {
        lex.fail(line, "invalid frame count '" + std::string(value) + "'");
      }
      haveFrames = true;
      framesLine = line;
    } else if (haveFrames && equalsNoCase(label, "Frame Time")) {
      m.frameTime = lex.number(value, line);
      if (!(m.frameTime > 0.0)) lex.fail(line, "Frame Time must be positive");
      haveTime = true;
    } else {
      lex.fail(line, std::string("expected '") + (haveFrames ? "Frame Time:" : "Frames:") +
                         "', found '" + label + ":'");
    }
  }

  m.values.reserve(static_cast<size_t>(m.frameCount) * m.channelCount);
  if (m.channelCount > 0) {
    for (int f = 0; f < m.frameCount; ++f) {
      while (!lex.atEnd() && lex.lineIsBlank()) lex.endLine();
      if (lex.atEnd()) {
        lex.fail(lex.line(), "truncated MOTION block: 'Frames: " + std::to_string(m.frameCount) +
                                 "' at " + lineText(framesLine) + " but the file ends after " +
                                 std::to_string(f) + " frames");
      }
      const int line = lex.line();
      const int n = lex.frameValues(m.values);
      if (n != m.channelCount) {
        lex.fail(line, "frame " + std::to_string(f) + " has " + std::to_string(n) +
                           " values, expected " + std::to_string(m.channelCount) +
                           (n < m.channelCount ? " (too few)" : " (too many)"));
      }
      lex.endLine();
    }
    int extra = 0;
    while (!lex.atEnd()) {
      if (!lex.lineIsBlank()) ++extra;
      lex.endLine();
    }
    if (extra > 0) {
      logWarning(source.string() + ": ignored " + std::to_string(extra) +
                 " line(s) after the declared " + std::to_string(m.frameCount) + " frames");
    }
  }
  return m;
}

BvhMotion readBvh(const std::filesystem::path& path) {
  return parseBvh(readTextFile(path), path);
}

std::string formatBvh(const BvhMotion& motion) {
  std::string out = "HIERARCHY\n";
  std::vector<int> depth(motion.joints.size(), 0);
  std::vector<int> open;  // joint stack
  auto indent = [&](int d) { out.append(static_cast<size_t>(d), '\t'); };
  auto closeTo = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      indent(depth[open.back()]);
      out += "}\n";
      open.pop_back();
    }
  };
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    const BvhJoint& jt = motion.joints[j];
    closeTo(jt.parent);
    depth[j] = jt.parent < 0 ? 0 : depth[jt.parent] + 1;
    indent(depth[j]);
    out += jt.endSite ? std::string("End Site") : (jt.parent < 0 ? "ROOT " : "JOINT ") + jt.name;
    out += "\n";
    indent(depth[j]);
    out += "{\n";
    indent(depth[j] + 1);
    out += "OFFSET";
    for (int i = 0; i < 3; ++i) {
      out += ' ';
      appendNumber(out, jt.offset[i]);
    }
    out += "\n";
    if (!jt.endSite) {
      indent(depth[j] + 1);
      out += "CHANNELS " + std::to_string(jt.channels.size());
      for (BvhChannel c : jt.channels) {
        out += ' ';
        out += bvhChannelName(c);
      }
      out += "\n";
    }
    open.push_back(static_cast<int>(j));
  }
  closeTo(-1);
  out += "MOTION\nFrames: " + std::to_string(motion.frameCount) + "\nFrame Time: ";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), motion.frameTime);
  out.append(buf, res.ptr);
  out += "\n";
  for (int f = 0; f < motion.frameCount; ++f) {
    const double* v = motion.frame(f);
    for (int c = 0; c < motion.channelCount; ++c) {
      if (c) out += ' ';
      appendNumber(out, v[c]);
    }
    out += "\n";
  }
  return out;
}

Eigen::Matrix3d bvhLocalRotation(const BvhJoint& joint, const double* frame) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (size_t i = 0; i < joint.channels.size(); ++i) {
    const int c = static_cast<int>(joint.channels[i]);
    if (c >= 3) r = r * axisRotation(c - 3, frame[joint.firstChannel + static_cast<int>(i)]);
  }
  return r;
}

Eigen::Isometry3d bvhLocalTransform(const BvhJoint& joint, const double* frame) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  Eigen::Vector3d offset = joint.offset;
  for (size_t i = 0; i < joint.channels.size(); ++i) {
    const int c = static_cast<int>(joint.channels[i]);
    if (c < 3) offset[c] = frame[joint.firstChannel + static_cast<int>(i)];
  }
  t.translation() = offset;
  t.linear() = bvhLocalRotation(joint, frame);
  return t;
}

void bvhGlobalTransforms(const BvhMotion& motion, const double* frame,
                         std::vector<Eigen::Isometry3d>& out) {
  out.resize(motion.joints.size());
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    const BvhJoint& jt = motion.joints[j];
    const Eigen::Isometry3d local = bvhLocalTransform(jt, frame);
    out[j] = jt.parent < 0 ? local : out[static_cast<size_t>(jt.parent)] * local;
  }
}

std::vector<Eigen::Isometry3d> bvhGlobalTransforms(const BvhMotion& motion, int f) {
  std::vector<Eigen::Isometry3d> out;
  bvhGlobalTransforms(motion, motion.frame(f), out);
  return out;
}

std::vector<Eigen::Vector3d> bvhRestPositions(const BvhMotion& motion) {
  std::vector<Eigen::Vector3d> p(motion.joints.size());
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    const BvhJoint& jt = motion.joints[j];
    p[j] = jt.parent < 0 ? jt.offset : Eigen::Vector3d(p[static_cast<size_t>(jt.parent)] + jt.offset);
  }
  return p;
}

}  // namespace simulcap
