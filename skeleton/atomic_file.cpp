#include "skeleton/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include <signal.h>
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

long temp_file_pid(const std::string& name) {
  // ".<name>.tmp.<pid>.<n>": hidden, and ending in ".tmp.<digits>.<digits>".
  if (name.size() < 2 || name[0] != '.') return -1;
  const std::size_t last_dot = name.rfind('.');
  if (last_dot == std::string::npos || last_dot + 1 == name.size()) return -1;
  for (std::size_t i = last_dot + 1; i < name.size(); ++i)
    if (name[i] < '0' || name[i] > '9') return -1;
  const std::size_t pid_dot = name.rfind('.', last_dot - 1);
  if (pid_dot == std::string::npos || pid_dot + 1 == last_dot || pid_dot < 4) return -1;
  if (name.compare(pid_dot - 4, 4, ".tmp") != 0 || pid_dot - 4 == 0) return -1;
  long pid = 0;
  for (std::size_t i = pid_dot + 1; i < last_dot; ++i) {
    if (name[i] < '0' || name[i] > '9' || pid > 99999999) return -1;
    pid = pid * 10 + (name[i] - '0');
  }
  return pid > 0 ? pid : -1;
}

std::size_t remove_stale_temp_files(const std::filesystem::path& dir) {
  std::size_t removed = 0;
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const long pid = temp_file_pid(it->path().filename().string());
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    // ESRCH: no such process. EPERM means it runs under another user: keep its file.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    if (std::filesystem::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

}  // namespace t2m
