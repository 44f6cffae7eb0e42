#include "model/dataset/layout_writer.h"

#include <unistd.h>

#include <system_error>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m::dataset {
namespace fs = std::filesystem;

namespace {
const char* const kFolders[] = {"new_joints", "new_joint_vecs", "texts"};
}

LayoutWriter::LayoutWriter(const fs::path& out, bool replace) : out_(fs::absolute(out)), replace_(replace) {
  const fs::path parent = out_.parent_path();
  if (!fs::is_directory(parent)) fail(out_.string(), "", "parent folder " + parent.string() + " does not exist");
  if (fs::exists(out_) && !replace)
    fail(out_.string(), "", "already exists (remove it or pass --force to replace it)");
  if (::access(parent.c_str(), W_OK) != 0) fail(out_.string(), "", "parent folder is not writable");
  staging_ = parent / (out_.filename().string() + ".partial-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging_, ec);  // a leftover of an earlier run with the same pid
  for (const char* sub : kFolders) {
    fs::create_directories(staging_ / sub, ec);
    if (ec) fail(staging_.string(), "", "cannot create folder: " + ec.message());
  }
}

LayoutWriter::~LayoutWriter() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void LayoutWriter::write_motion(const std::string& name, const JointMotion& joints, const FeatureMotion& features) const {
  write_joints_npy(staging_ / "new_joints" / (name + ".npy"), joints);
  write_features_npy(staging_ / "new_joint_vecs" / (name + ".npy"), features);
}

void LayoutWriter::write_texts(const std::string& name, const std::vector<TextLine>& lines) const {
  std::string body;
  for (const auto& l : lines) body += format_text_line(l) + "\n";
  write_file_atomic(staging_ / "texts" / (name + ".txt"), body);
}

void LayoutWriter::rename_item(const std::string& from, const std::string& to) const {
  const std::pair<const char*, const char*> files[] = {
      {"new_joints", ".npy"}, {"new_joint_vecs", ".npy"}, {"texts", ".txt"}};
  for (const auto& [dir, ext] : files) {
    std::error_code ec;
    fs::rename(staging_ / dir / (from + ext), staging_ / dir / (to + ext), ec);
    if (ec) fail((staging_ / dir / (from + ext)).string(), "", "cannot rename to " + to + ext + ": " + ec.message());
  }
}

void LayoutWriter::write_list(const std::string& file, const std::vector<std::string>& ids) const {
  std::string body;
  for (const auto& id : ids) body += id + "\n";
  write_file_atomic(staging_ / file, body);
}

void LayoutWriter::write_file(const std::string& relative, std::string_view bytes) const {
  write_file_atomic(staging_ / relative, bytes);
}

void LayoutWriter::write_vector_npy(const std::string& file, const std::vector<float>& values) const {
  write_npy(staging_ / file, values.data(), {values.size()});
}

void LayoutWriter::commit() {
  if (committed_) return;
  std::error_code ec;
  fs::path old;
  if (fs::exists(out_)) {
    if (!replace_) fail(out_.string(), "", "appeared while building; not replaced");
    old = out_.parent_path() / (out_.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::rename(out_, old, ec);
    if (ec) fail(out_.string(), "", "cannot move the old folder aside: " + ec.message());
  }
  fs::rename(staging_, out_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, out_, ec);
    fail(out_.string(), "", "cannot rename " + staging_.string() + " onto it: " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace t2m::dataset
