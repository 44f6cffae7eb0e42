// Word vectors: the GloVe text reader/writer and the T2M vocabulary + .npy matrix reader.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "model/text/word_vectors.h"
#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace {

using t2m::text::WordVectors;

std::filesystem::path temp_dir() {
  const auto dir = std::filesystem::temp_directory_path() / "t2m_word_vectors_test";
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path write(const std::string& name, const std::string& text) {
  const auto path = temp_dir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  const std::string msg = error_of(f);
  ASSERT_FALSE(msg.empty()) << "no t2m::Error";
  for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

// ---------------------------------------------------------------- invalid input

TEST(GloveTextInvalid, Rejected) {
  const auto missing = temp_dir() / "missing.txt";
  expect_error([&] { t2m::text::read_glove_text(missing); }, {missing.string(), "cannot open"});
  const auto empty = write("empty.txt", "\n\n");
  expect_error([&] { t2m::text::read_glove_text(empty); }, {empty.string(), "no word vectors"});
  const auto short_row = write("short.txt", "a 1 2 3\nman 4 5 6\nkick 7 8\n");
  expect_error([&] { t2m::text::read_glove_text(short_row); },
               {short_row.string(), "line 3", "'kick' has 2 values, expected 3"});
  const auto long_row = write("long.txt", "a 1 2 3\n\nman 4 5 6 7\n");
  expect_error([&] { t2m::text::read_glove_text(long_row); }, {"line 3", "has 4 values, expected 3"});
  const auto word_only = write("word_only.txt", "a 1 2\nman\n");
  expect_error([&] { t2m::text::read_glove_text(word_only); }, {"line 2", "expected '<word> <value> ...'"});
  const auto not_number = write("nan.txt", "a 1 2\nman 4 x5\n");
  expect_error([&] { t2m::text::read_glove_text(not_number); }, {"line 2", "value 2 ('x5') is not a finite number"});
  const auto inf = write("inf.txt", "a 1 inf\n");
  expect_error([&] { t2m::text::read_glove_text(inf); }, {"line 1", "not a finite number"});
  const auto dup = write("dup.txt", "a 1 2\nman 3 4\na 5 6\n");
  expect_error([&] { t2m::text::read_glove_text(dup); }, {"line 3", "'a' appears twice"});
  const auto header = write("header.txt", "3 2\na 1 2\nman 3 4\n");
  expect_error([&] { t2m::text::read_glove_text(header); }, {"line 1", "announces 3 words, the file has 2"});
}

TEST(VocabNpyInvalid, Rejected) {
  const auto words = write("words3.txt", "sos\neos\nunk\n");
  const auto missing = temp_dir() / "missing.npy";
  expect_error([&] { t2m::text::read_vocab_npy(words, missing); }, {missing.string()});
  const std::vector<float> m(4 * 2, 0.5f);
  const auto rows4 = temp_dir() / "rows4.npy";
  t2m::write_npy(rows4, m.data(), {4, 2});
  expect_error([&] { t2m::text::read_vocab_npy(words, rows4); }, {rows4.string(), "has 4 rows", "has 3 words"});
  const auto flat = temp_dir() / "flat.npy";
  t2m::write_npy(flat, m.data(), {8});
  expect_error([&] { t2m::text::read_vocab_npy(words, flat); }, {"expected a (words, dim) matrix"});
  const auto two_words = write("two_words.txt", "sos\neos unk\n");
  expect_error([&] { t2m::text::read_vocab_npy(two_words, rows4); }, {"line 2", "exactly one word"});
  expect_error([&] { t2m::text::read_vocab_npy(temp_dir() / "nowords.txt", rows4); }, {"cannot open"});
}

TEST(WordVectorsInvalid, AddChecksRows) {
  WordVectors v;
  const float row[3] = {1, 2, 3};
  v.add("a", row, 3);
  expect_error([&] { v.add("b", row, 2); }, {"'b'", "has 2 values, expected 3"});
  expect_error([&] { v.add("a", row, 3); }, {"'a'", "appears twice"});
}

// ---------------------------------------------------------------- valid cases

TEST(GloveText, ReadsWritesRoundTrip) {
  const auto path = write("ok.txt", "unk 0 0 0\nman 0.5 -1.25 3e-2\r\nkick 1 2 3\n");
  const WordVectors v = t2m::text::read_glove_text(path);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v.dim, 3u);
  EXPECT_EQ(v.words, (std::vector<std::string>{"unk", "man", "kick"}));
  ASSERT_NE(v.find("man"), nullptr);
  EXPECT_FLOAT_EQ(v.find("man")[1], -1.25f);
  EXPECT_FLOAT_EQ(v.find("man")[2], 0.03f);
  EXPECT_EQ(v.find("woman"), nullptr);
  EXPECT_TRUE(v.contains("kick"));

  const auto out = temp_dir() / "roundtrip.txt";
  t2m::text::write_glove_text(out, v);
  const WordVectors back = t2m::text::read_glove_text(out);
  EXPECT_EQ(back.words, v.words);
  EXPECT_EQ(back.data, v.data);

  // fastText .vec files start with "<count> <dim>".
  const WordVectors vec = t2m::text::read_glove_text(write("ok.vec", "2 2\na 1 2\nb 3 4\n"));
  EXPECT_EQ(vec.size(), 2u);
  EXPECT_EQ(vec.dim, 2u);
}

TEST(VocabNpy, RealT2MVocabularyIndexIsLineNumber) {
  T2M_REQUIRE_SHARED("data/t2m-vocab/words.txt");
  const auto words = t2m::test::shared_path("data/t2m-vocab/words.txt");
  constexpr std::size_t kRows = 4199, kDim = 4;
  std::vector<double> m(kRows * kDim);
  for (std::size_t i = 0; i < kRows; ++i)
    for (std::size_t k = 0; k < kDim; ++k) m[i * kDim + k] = double(i) + 0.25 * double(k);
  const auto npy = temp_dir() / "vocab_f8.npy";
  t2m::write_npy(npy, m.data(), {kRows, kDim});
  const WordVectors v = t2m::text::read_vocab_npy(words, npy);
  ASSERT_EQ(v.size(), kRows);
  EXPECT_EQ(v.dim, kDim);
  // The official list starts ['sos', 'eos', 'unk', 'a', 'man', 'kick', ...].
  const std::vector<std::string> head = {"sos", "eos", "unk", "a", "man", "kick"};
  for (std::size_t i = 0; i < head.size(); ++i) {
    EXPECT_EQ(v.words[i], head[i]);
    EXPECT_EQ(v.index.at(head[i]), i);
    EXPECT_FLOAT_EQ(v.find(head[i])[0], float(i));
  }
  EXPECT_FLOAT_EQ(v.find("kick")[3], 5.75f);
  EXPECT_FALSE(v.contains("feet"));  // 'feet' is not in the vocabulary (docs/official_t2m.md §5.3)
}

}  // namespace
