#include "trackride/output.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace trackride {

void append_g10(std::string& out, double value) {
  char number[32];
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
  out.append(number, std::to_chars(number, number + sizeof number, value, std::chars_format::general, 10).ptr);
#else  // the browser's libc++ (emscripten 3.1.6) has no floating-point to_chars: the same text, slower
  out.append(number, static_cast<std::size_t>(std::snprintf(number, sizeof number, "%.10g", value)));
#endif
}
namespace {

std::string private_temporary(const std::string& path) {
  static std::atomic<long> counter{0};
  return path + ".tmp." + std::to_string(getpid()) + "." + std::to_string(counter++);
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), tmp_(private_temporary(path_)) {
  file_ = std::fopen(tmp_.c_str(), "w");
  if (!file_) throw std::runtime_error(path_ + ": cannot open for writing (" + std::strerror(errno) + ")");
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!published_) std::remove(tmp_.c_str());
}

void AtomicFile::finish() {
  if (!file_) return;
  const bool ok = std::fflush(file_) == 0 && !std::ferror(file_);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) {
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_ + ": write failed; nothing written");
  }
}

void AtomicFile::publish() {
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_ + ": cannot rename into place (" + std::strerror(errno) + ")");
  }
  published_ = true;
}

void AtomicFile::commit() {
  finish();
  publish();
}

std::FILE* OutputSet::open(const std::string& path) {
  files_.push_back(std::make_unique<AtomicFile>(path));
  return files_.back()->handle();
}

void write_text_file(const std::string& path, const std::string& text) {
  AtomicFile f(path);
  std::fputs(text.c_str(), f.handle());
  f.commit();
}

void OutputSet::commit() {
  for (auto& f : files_) f->finish();
  for (auto& f : files_) f->publish();
}

DirectoryLock::DirectoryLock(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the output directory (" + ec.message() + ")");
  const std::string lock = (std::filesystem::path(dir) / ".trackride.lock").string();
  fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(dir + ": cannot write in the output directory (" + std::strerror(errno) + ")");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(dir + ": another trackride run is writing its outputs here; "
                             "wait for it to finish or give another --out");
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

}  // namespace trackride
