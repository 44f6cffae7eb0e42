// A tiny HumanML3D-layout dataset written by the training tests: smooth synthetic motions whose
// shape depends on the caption's verb (so text and motion are related and the losses can fall),
// whole-clip and timed captions, train/val/test lists, Mean/Std, and small word vectors.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "model/net_config.h"
#include "skeleton/npy.h"

namespace t2m::test {

inline constexpr int kFixtureDim = 263;
inline constexpr int kFixtureWordDim = 8;

// Networks small enough to train a few steps of every stage in seconds (trainer and sampling tests).
inline nets::NetConfig tiny_network() {
  nets::NetConfig n = nets::NetConfig::t2m();
  n.dim_word = kFixtureWordDim;
  n.dim_text_hidden = 8;
  n.dim_att_vec = 8;
  n.dim_z = 4;
  n.dim_movement_enc_hidden = 16;
  n.dim_movement_dec_hidden = 16;
  n.dim_movement_latent = 8;
  n.dim_pri_hidden = n.dim_pos_hidden = n.dim_dec_hidden = 16;
  n.dim_len_hidden = 8;
  n.dim_coemb_hidden = 8;
  n.dim_text_hidden_eval = 8;
  n.dim_motion_hidden_eval = 16;
  return n;
}

struct TinyDataset {
  std::filesystem::path dir;
  std::filesystem::path vectors;  // GloVe text
};

inline void write_text(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p) << s;
}

// `clips` motions per split, lengths 40..(40 + spread) frames.
inline TinyDataset make_tiny_dataset(const std::filesystem::path& dir, int train_clips = 24, int val_clips = 8,
                                     int spread = 40, unsigned seed = 1) {
  namespace fs = std::filesystem;
  fs::remove_all(dir);
  fs::create_directories(dir / "new_joint_vecs");
  fs::create_directories(dir / "texts");
  std::mt19937 rng(seed);
  const char* verbs[] = {"walk", "run", "jump", "wave"};
  const char* dirs[] = {"forward", "left", "right", "back"};
  std::vector<double> sum(kFixtureDim, 0.0), sq(kFixtureDim, 0.0);
  long long frames_total = 0;
  auto make_split = [&](const std::string& name, int count, int first) {
    std::string list;
    for (int c = 0; c < count; ++c) {
      char id[16];
      std::snprintf(id, sizeof id, "%06d", first + c);
      const int verb = c % 4, where = (c / 4) % 4;
      const int frames = 40 + static_cast<int>(rng() % static_cast<unsigned>(spread + 1));
      std::vector<float> m(static_cast<std::size_t>(frames) * kFixtureDim);
      for (int f = 0; f < frames; ++f)
        for (int d = 0; d < kFixtureDim; ++d) {
          const double phase = 0.05 * (verb + 1) * f + 0.1 * d + where;
          const double v = std::sin(phase) * (d % 7 == 0 ? 0.5 : 0.1) + 0.01 * verb;
          m[static_cast<std::size_t>(f) * kFixtureDim + d] = static_cast<float>(v);
          sum[d] += v;
          sq[d] += v * v;
        }
      frames_total += frames;
      t2m::write_npy(dir / "new_joint_vecs" / (std::string(id) + ".npy"), m.data(),
                     {static_cast<std::size_t>(frames), static_cast<std::size_t>(kFixtureDim)});
      std::string text = std::string("a person ") + verbs[verb] + "s " + dirs[where] + "#a/DET person/NOUN " +
                         verbs[verb] + "/VERB " + dirs[where] + "/ADV#0.0#0.0\n";
      text += std::string("someone ") + verbs[verb] + "s#someone/PRON " + verbs[verb] + "/VERB#0.0#0.0\n";
      write_text(dir / "texts" / (std::string(id) + ".txt"), text);
      list += std::string(id) + "\n";
    }
    write_text(dir / (name + ".txt"), list);
  };
  make_split("train", train_clips, 0);
  make_split("val", val_clips, 1000);
  make_split("test", 4, 2000);
  std::vector<float> mean(kFixtureDim), std_dev(kFixtureDim);
  for (int d = 0; d < kFixtureDim; ++d) {
    mean[d] = static_cast<float>(sum[d] / frames_total);
    std_dev[d] = static_cast<float>(std::sqrt(std::max(1e-6, sq[d] / frames_total - mean[d] * mean[d])));
  }
  t2m::write_npy(dir / "Mean.npy", mean.data(), {static_cast<std::size_t>(kFixtureDim)});
  t2m::write_npy(dir / "Std.npy", std_dev.data(), {static_cast<std::size_t>(kFixtureDim)});

  // Word vectors: every word of the captions plus sos/eos/unk.
  TinyDataset out{dir, dir / "vectors.txt"};
  std::string glove;
  const char* words[] = {"sos", "eos", "unk", "a", "person", "someone", "walk", "run", "jump", "wave",
                         "forward", "left", "right", "back"};
  int w = 0;
  for (const char* word : words) {
    glove += word;
    for (int i = 0; i < kFixtureWordDim; ++i) glove += " " + std::to_string(std::sin(1.3 * w + 0.7 * i));
    glove += "\n";
    ++w;
  }
  write_text(out.vectors, glove);
  return out;
}

}  // namespace t2m::test
