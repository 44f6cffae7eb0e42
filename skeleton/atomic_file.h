// Writing outputs so that nothing is ever left half-written: the bytes go to a temporary file in
// the destination folder, are flushed and fsynced, and only then renamed over the target.
// A failure at any point removes the temporary file and throws t2m::Error naming the path.
#pragma once

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace t2m {

class AtomicFile {
 public:
  // Opens "<dir>/.<name>.tmp.<pid>.<n>" for writing; throws t2m::Error if the folder is missing or
  // not writable.
  explicit AtomicFile(const std::filesystem::path& target);
  ~AtomicFile();  // Not committed: the temporary file is removed.
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  // Flush, fsync, close and rename onto the target. Throws t2m::Error (temp removed) on failure.
  void commit();

  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temp_path() const { return temp_; }
  // For libraries that write through a FILE* (stb, giflib): valid until commit().
  std::FILE* stream() { return file_; }

 private:
  void abandon() noexcept;
  std::filesystem::path target_;
  std::filesystem::path temp_;
  std::FILE* file_ = nullptr;
};

// Whole-buffer convenience: AtomicFile f(path); f.write(bytes); f.commit();
void write_file_atomic(const std::filesystem::path& target, std::string_view bytes);

// A writer killed by SIGKILL (or a power cut) cannot remove its temporary file: it stays as
// "<dir>/.<name>.tmp.<pid>.<n>", hidden and never mistaken for an output. This removes those
// of processes that no longer run (a live pid's file may be being written and is kept) and
// returns how many it removed. Commands that write into a folder call it once before starting.
std::size_t remove_stale_temp_files(const std::filesystem::path& dir);
// The pid in a temporary file name made by AtomicFile, or -1 for any other name.
long temp_file_pid(const std::string& filename);

}  // namespace t2m
