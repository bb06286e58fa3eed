#include "base/Files.h"

#include "base/FileSink.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "base/Error.h"

namespace simulcap {

fs::path temporarySibling(const fs::path& path) {
  const std::string name =
      "." + path.stem().string() + ".tmp" + std::to_string(::getpid()) + path.extension().string();
  return path.parent_path() / name;
}

void writeFileAtomic(const fs::path& path, const std::function<void(const fs::path&)>& writer) {
  if (!path.parent_path().empty() && !fs::is_directory(path.parent_path())) {
    throw InputError(path.parent_path(), "output folder does not exist");
  }
  if (fs::is_directory(path)) throw InputError(path, "output path is a directory");
  const fs::path tmp = temporarySibling(path);
  try {
    writer(tmp);
    if (!fs::exists(tmp)) throw std::runtime_error("writer produced no file");
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void writeTextFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

void writeTextAtomic(const fs::path& path, const std::string& text) {
  writeFileAtomic(path, [&](const fs::path& tmp) { writeTextFile(tmp, text); });
}

std::string readTextFile(const fs::path& path) {
  requireFile(path, "file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot be opened for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void requireFile(const fs::path& path, const std::string& what) {
  if (!fs::exists(path)) throw InputError(path, what + " is missing");
  if (!fs::is_regular_file(path)) throw InputError(path, what + " is not a regular file");
}

void requireDirectory(const fs::path& path, const std::string& what) {
  if (!fs::exists(path)) throw InputError(path, what + " is missing");
  if (!fs::is_directory(path)) throw InputError(path, what + " is not a directory");
}

std::string frameFileName(int index, const std::string& extension) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d", index);
  return buf + extension;
}

FileSink FileSink::folder(const fs::path& dir) {
  fs::create_directories(dir);
  FileSink sink;
  sink.write = [dir](const std::string& rel, const std::function<void(const fs::path&)>& writer) {
    const fs::path p = dir / rel;
    fs::create_directories(p.parent_path());
    writeFileAtomic(p, writer);
  };
  sink.has = [dir](const std::string& rel) { return fs::exists(dir / rel); };
  return sink;
}

void writeFloatFile(const fs::path& path, const std::vector<float>& values) {
  writeFileAtomic(path, [&](const fs::path& tmp) {
    std::ofstream os(tmp, std::ios::binary);
    const std::uint64_t n = values.size();
    os.write(reinterpret_cast<const char*>(&n), sizeof n);
    os.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(sizeof(float) * values.size()));
    if (!os) throw std::runtime_error(tmp.string() + ": cannot write");
  });
}

std::vector<float> readFloatFile(const fs::path& path) {
  std::ifstream is(path, std::ios::binary);
  std::uint64_t n = 0;
  is.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!is || n > (1ull << 32)) throw InputError(path, "corrupt float file");
  std::vector<float> v(n);
  is.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(sizeof(float) * n));
  if (!is) throw InputError(path, "truncated float file");
  return v;
}

}  // namespace simulcap
