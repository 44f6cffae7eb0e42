#include "skeleton/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include <unistd.h>

#include "skeleton/error.h"

namespace t2m {
namespace {
std::atomic<unsigned> g_counter{0};

std::string errno_text() { return std::strerror(errno); }
}  // namespace

AtomicFile::AtomicFile(const std::filesystem::path& target) : target_(target) {
  std::filesystem::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    fail(target.string(), "", "output folder does not exist: " + dir.string());
  temp_ = dir / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                 std::to_string(g_counter++));
  file_ = std::fopen(temp_.c_str(), "wb");
  if (!file_) fail(target.string(), "", "cannot create a file in " + dir.string() + ": " + errno_text());
}

AtomicFile::~AtomicFile() { abandon(); }

void AtomicFile::abandon() noexcept {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  if (!temp_.empty()) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
    temp_.clear();
  }
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (!file_) fail(target_.string(), "", "write after commit");
  if (size && std::fwrite(data, 1, size, file_) != size) {
    std::string why = errno_text();
    abandon();
    fail(target_.string(), "", "write failed: " + why);
  }
}

void AtomicFile::commit() {
  if (!file_) fail(target_.string(), "", "commit twice");
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0) {
    std::string why = errno_text();
    abandon();
    fail(target_.string(), "", "write failed: " + why);
  }
  if (std::fclose(file_) != 0) {
    file_ = nullptr;
    std::string why = errno_text();
    abandon();
    fail(target_.string(), "", "write failed: " + why);
  }
  file_ = nullptr;
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) {
    abandon();
    fail(target_.string(), "", "cannot rename the finished file into place: " + ec.message());
  }
  temp_.clear();
}

void write_file_atomic(const std::filesystem::path& target, std::string_view bytes) {
  AtomicFile f(target);
  f.write(bytes);
  f.commit();
}

}  // namespace t2m
