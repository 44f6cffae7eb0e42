// Writes a dataset in HumanML3D's layout (new_joints/, new_joint_vecs/, texts/, train/val/test
// lists, Mean.npy, Std.npy, index.csv) so that nothing is ever half-written: everything goes into
// a staging folder "<out>.partial-<pid>" beside the output (each file itself through
// t2m::AtomicFile), and commit() renames the staging folder onto <out>. Until then <out> is
// untouched; a writer destroyed without commit() removes its staging folder.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "model/dataset/text_lines.h"
#include "skeleton/motion.h"

namespace t2m::dataset {

class LayoutWriter {
 public:
  // Throws t2m::Error if <out> exists (unless replace) or its parent folder is missing or not
  // writable.
  LayoutWriter(const std::filesystem::path& out, bool replace);
  ~LayoutWriter();
  LayoutWriter(const LayoutWriter&) = delete;
  LayoutWriter& operator=(const LayoutWriter&) = delete;

  // Safe to call from several threads for different names.
  void write_motion(const std::string& name, const JointMotion& joints, const FeatureMotion& features) const;
  void write_texts(const std::string& name, const std::vector<TextLine>& lines) const;
  // Renames a motion and its texts written under a provisional name (ids are given once every
  // take is known, in a fixed order, whatever order the threads finished in).
  void rename_item(const std::string& from, const std::string& to) const;
  void write_list(const std::string& file, const std::vector<std::string>& ids) const;  // one id a line
  void write_file(const std::string& relative, std::string_view bytes) const;
  void write_vector_npy(const std::string& file, const std::vector<float>& values) const;

  // Atomically publishes the staging folder as <out> (replacing an old <out> if allowed).
  void commit();

  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& out() const { return out_; }

 private:
  std::filesystem::path out_, staging_;
  bool replace_ = false;
  bool committed_ = false;
};

}  // namespace t2m::dataset
