// Output stage: files are written under private temporary names and renamed
// into place together when the whole set is complete, so a failed run leaves
// nothing half-written behind and two runs never mix their files.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace trackride {

class AtomicFile {
 public:
  /// Opens a temporary name private to this process and file beside `path`
  /// ("<path>.tmp.<pid>.<n>"); throws std::runtime_error naming the path.
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::FILE* handle() { return file_; }
  /// Flushes and closes; throws on any I/O error (a full disk), removing it.
  void finish();
  /// Renames the finished file into place; throws if that fails.
  void publish();
  /// finish() then publish().
  void commit();

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
  bool published_ = false;
};

/// Appends `value` as printf's "%.10g" writes it (the tables' and time
/// series' number format), by std::to_chars, which the standard makes the
/// same text at a fraction of printf's cost.
void append_g10(std::string& out, double value);

/// Writes `text` to `path` through an AtomicFile: the whole file or none.
/// Throws std::runtime_error naming the path.
void write_text_file(const std::string& path, const std::string& text);

/// Files that belong together: each is written to its own temporary name,
/// and commit() first finishes every one (any write error: none is
/// published) and then renames them all into place.
class OutputSet {
 public:
  /// Stages `path` (its directory must exist); throws naming the path.
  std::FILE* open(const std::string& path);
  void commit();

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
};

/// An exclusive lock on an output directory (created if missing), held for
/// the object's life through DIR/.trackride.lock (flock: released however
/// the process ends). A second run on the same directory is refused with a
/// clear message rather than mixing its files with the first's.
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::string& dir);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace trackride
