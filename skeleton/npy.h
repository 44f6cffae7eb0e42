// NumPy .npy files: the format of every HumanML3D motion, feature and statistics file.
// Reads format versions 1.0, 2.0 and 3.0 with little-endian float32 ('<f4') or float64 ('<f8')
// data in C order; anything else is a t2m::Error naming the file and the problem. Sizes are
// checked against the real file size before anything is allocated, so a garbled header cannot
// make us allocate gigabytes. Writes version 1.0 (2.0 only if the header would not fit) through
// t2m::AtomicFile.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "skeleton/motion.h"

namespace t2m {

enum class NpyDtype { F4, F8 };

// An array as stored: values stay in the file's own type (no widening of float32 files, which
// are the common case), in C order. Exactly one of f4 / f8 is filled, per dtype.
struct NpyArray {
  std::vector<std::size_t> shape;  // empty for a 0-d scalar
  NpyDtype dtype = NpyDtype::F4;
  std::vector<float> f4;
  std::vector<double> f8;

  std::size_t size() const { return dtype == NpyDtype::F4 ? f4.size() : f8.size(); }
  std::size_t ndim() const { return shape.size(); }
  std::vector<float> as_float() const;    // copy, narrowed from f8 if needed
  std::vector<double> as_double() const;  // copy, widened from f4 if needed
  double at(std::size_t flat_index) const { return dtype == NpyDtype::F4 ? f4[flat_index] : f8[flat_index]; }
};

NpyArray read_npy(const std::filesystem::path& path);

// <f4 (float) or <f8 (double), C order. shape may be empty (a scalar) or contain zeros.
void write_npy(const std::filesystem::path& path, const float* data, const std::vector<std::size_t>& shape);
void write_npy(const std::filesystem::path& path, const double* data, const std::vector<std::size_t>& shape);

// Motion files. read_* accept <f4 and <f8 (narrowed to float), require the shape (F, J, 3) or
// (F, D) with F >= 1, and reject NaN/inf naming the first bad frame. fps is left at the
// JointMotion/FeatureMotion default (20): .npy files do not store it.
JointMotion read_joints_npy(const std::filesystem::path& path);
FeatureMotion read_features_npy(const std::filesystem::path& path);
// Written as <f4; throw t2m::Error for inconsistent sizes or NaN/inf (nothing is written then).
void write_joints_npy(const std::filesystem::path& path, const JointMotion& motion);
void write_features_npy(const std::filesystem::path& path, const FeatureMotion& motion);

}  // namespace t2m
