// Output stage: files are written to a temporary name and renamed into place
// on commit(), so a failed run leaves nothing half-written behind.
#pragma once

#include <cstdio>
#include <string>

namespace trackride {

class AtomicFile {
 public:
  /// Opens `path`.tmp for writing; throws std::runtime_error naming the path.
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::FILE* handle() { return file_; }
  /// Flushes, closes and renames into place; throws on any I/O error.
  void commit();

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
};

}  // namespace trackride
