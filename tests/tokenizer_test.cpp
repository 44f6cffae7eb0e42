// The text front end: caption -> HumanML3D `word/UPOS` tokens (model/text/caption_tokenizer.h),
// with the splitter, the WordNet lexicon and the tagger underneath.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "model/text/caption_tokenizer.h"
#include "model/text/word_splitter.h"
#include "model/text/wordnet_lexicon.h"
#include "shared_data.h"
#include "skeleton/error.h"

namespace {

using t2m::text::CaptionTokenizer;
using t2m::text::WordClass;

const std::filesystem::path kWordNet = t2m::text::WordNetConfig{}.dir;

#define REQUIRE_WORDNET()                                                                      \
  do {                                                                                         \
    if (!std::filesystem::exists(kWordNet / "index.noun"))                                     \
      GTEST_SKIP() << "WordNet absent at " << kWordNet << " (apt-get install wordnet-base)"; \
  } while (0)

const CaptionTokenizer& tokenizer() {
  static const CaptionTokenizer t;
  return t;
}

std::string tokens_of(const std::string& caption) {
  return CaptionTokenizer::join(tokenizer().tokenize(caption));
}

std::vector<std::string> pieces(const std::string& text) {
  std::vector<std::string> out;
  for (const auto& p : t2m::text::split_words(text)) out.push_back(p.text);
  return out;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}

std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("t2m_tokenizer_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// ---------------------------------------------------------------- invalid input

TEST(TokenizerInvalid, EmptyCaption) {
  REQUIRE_WORDNET();
  EXPECT_NE(error_of([] { tokenizer().tokenize(""); }).find("empty caption"), std::string::npos);
  EXPECT_NE(error_of([] { tokenizer().tokenize(" \t\n"); }).find("empty caption"), std::string::npos);
  // Only hyphens: nothing is left once they are removed.
  EXPECT_NE(error_of([] { tokenizer().tokenize("---"); }).find("empty caption"), std::string::npos);
}

TEST(TokenizerInvalid, NonUtf8Bytes) {
  REQUIRE_WORDNET();
  struct Case { std::string text; std::string byte; };
  const std::vector<Case> cases = {
      {"\xff\xfe walks", "byte 0"},          // not a UTF-8 lead byte
      {"a man caf\xc3", "byte 9"},           // truncated 2-byte sequence
      {"a \xc0\xaf man", "byte 2"},          // overlong '/'
      {"a \xed\xa0\x80 man", "byte 2"},      // UTF-16 surrogate
      {"walks \x80", "byte 6"},              // stray continuation byte
      {"\xf4\x90\x80\x80", "byte 0"},        // beyond U+10FFFF
  };
  for (const auto& c : cases) {
    const std::string msg = error_of([&] { tokenizer().tokenize(c.text, "captions.txt:3"); });
    EXPECT_NE(msg.find("captions.txt:3"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.byte), std::string::npos) << msg;
    EXPECT_NE(msg.find("invalid UTF-8"), std::string::npos) << msg;
  }
}

TEST(TokenizerInvalid, OnlyPunctuationOrNumbers) {
  REQUIRE_WORDNET();
  for (const std::string text : {"...", "!?", "4 90 180.", "'s", "(-)", "10% 2.5"}) {
    const std::string msg = error_of([&] { tokenizer().tokenize(text); });
    EXPECT_NE(msg.find("no word left"), std::string::npos) << text << ": " << msg;
  }
}

TEST(TokenizerInvalid, MissingWordNetFolder) {
  const auto dir = temp_dir("no_wordnet") / "absent";
  t2m::text::CaptionTokenizerConfig config;
  config.wordnet.dir = dir;
  const std::string msg = error_of([&] { CaptionTokenizer t(config); });
  EXPECT_NE(msg.find(dir.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("WordNet folder not found"), std::string::npos) << msg;
}

TEST(TokenizerInvalid, IncompleteOrDamagedWordNet) {
  REQUIRE_WORDNET();
  const auto dir = temp_dir("partial_wordnet");
  std::filesystem::copy_file(kWordNet / "index.noun", dir / "index.noun");
  t2m::text::WordNetConfig config{dir};
  std::string msg = error_of([&] { t2m::text::WordNetLexicon::load(config); });
  EXPECT_NE(msg.find((dir / "noun.exc").string()), std::string::npos) << msg;

  // A verb index whose third line has the wrong part of speech.
  for (const char* f : {"noun.exc", "verb.exc", "adj.exc", "adv.exc", "index.adj", "index.adv", "cntlist.rev"})
    std::filesystem::copy_file(kWordNet / f, dir / f);
  std::ofstream(dir / "index.verb") << "walk v 10 8 ! @ 10 5 01904948\nrun v 1 0 1 0 0\nleg n 1 0 1 0 0\n";
  msg = error_of([&] { t2m::text::WordNetLexicon::load(config); });
  EXPECT_NE(msg.find("index.verb: line 3"), std::string::npos) << msg;
}

// ---------------------------------------------------------------- splitting

TEST(WordSplitter, SpacyLikePieces) {
  struct Case { std::string text; std::vector<std::string> pieces; };
  const std::vector<Case> cases = {
      {"a man kicks.", {"a", "man", "kicks", "."}},
      {"the person's arm", {"the", "person", "'s", "arm"}},
      {"the person\xe2\x80\x99s arm", {"the", "person", "\xe2\x80\x99s", "arm"}},
      {"he can't, won't, don't", {"he", "ca", "n't", ",", "wo", "n't", ",", "do", "n't"}},
      {"they're walking", {"they", "'re", "walking"}},
      {"cannot dont", {"can", "not", "do", "nt"}},
      {"walks,turns", {"walks", ",", "turns"}},
      {"left/right (twice)", {"left", "/", "right", "(", "twice", ")"}},
      {"\"jumps\" ...", {"\"", "jumps", "\"", "..."}},
      {"walks...then", {"walks", "...", "then"}},
      {"10m 2.5kg 90\xc2\xb0", {"10", "m", "2.5", "kg", "90\xc2\xb0"}},
      {"e.g.", {"e.g", "."}},
  };
  for (const auto& c : cases) EXPECT_EQ(pieces(c.text), c.pieces) << c.text;
}

TEST(WordSplitter, AlphabeticLikePython) {
  EXPECT_TRUE(t2m::text::is_alphabetic("walk"));
  EXPECT_TRUE(t2m::text::is_alphabetic("caf\xc3\xa9"));
  EXPECT_FALSE(t2m::text::is_alphabetic("'s"));
  EXPECT_FALSE(t2m::text::is_alphabetic("n't"));
  EXPECT_FALSE(t2m::text::is_alphabetic("3rd"));
  EXPECT_FALSE(t2m::text::is_alphabetic("90\xc2\xb0"));
  EXPECT_FALSE(t2m::text::is_alphabetic(""));
  EXPECT_EQ(t2m::text::lower_case("A Person \xc3\x89T\xc3\x89"), "a person \xc3\xa9t\xc3\xa9");
}

// ---------------------------------------------------------------- lexicon and lemmas

TEST(WordNetLexicon, IrregularAndRegularForms) {
  REQUIRE_WORDNET();
  const auto& lex = tokenizer().lexicon();
  struct Case { std::string word; WordClass c; std::string lemma; };
  const std::vector<Case> cases = {
      {"feet", WordClass::Noun, "foot"},  {"ran", WordClass::Verb, "run"},
      {"goes", WordClass::Verb, "go"},    {"stood", WordClass::Verb, "stand"},
      {"knees", WordClass::Noun, "knee"}, {"men", WordClass::Noun, "man"},
      {"stairs", WordClass::Noun, "stair"}, {"punches", WordClass::Verb, "punch"},
      {"uses", WordClass::Verb, "use"},   {"hopping", WordClass::Verb, "hop"},
      {"walking", WordClass::Verb, "walk"}, {"waved", WordClass::Verb, "wave"},
      {"lies", WordClass::Verb, "lie"},   {"higher", WordClass::Adj, "high"},
      // No rule result in the index: spaCy falls back to the first rule result.
      {"zumbas", WordClass::Noun, "zumba"},
  };
  for (const auto& c : cases) EXPECT_EQ(lex.lemmatize(c.word, c.c), c.lemma) << c.word;
  EXPECT_TRUE(lex.is_lemma("walk", WordClass::Verb));
  EXPECT_FALSE(lex.is_lemma("walks", WordClass::Verb));
  EXPECT_GT(lex.frequency("walk", WordClass::Verb), lex.frequency("walk", WordClass::Noun));
  EXPECT_GT(lex.frequency("leg", WordClass::Noun), lex.frequency("leg", WordClass::Verb));
}

TEST(Tokenizer, IrregularFormsInContext) {
  REQUIRE_WORDNET();
  struct Case { std::string caption; std::string tokens; };
  const std::vector<Case> cases = {
      {"the person stomps their feet", "the/DET person/NOUN stomp/VERB their/DET foot/NOUN"},
      {"a man ran forward", "a/DET man/NOUN run/VERB forward/ADV"},
      {"a person goes down", "a/DET person/NOUN go/VERB down/ADP"},
      {"the man stood up", "the/DET man/NOUN stand/VERB up/ADP"},
      {"a person bends their knees", "a/DET person/NOUN bend/VERB their/DET knee/NOUN"},
      // 'left' is never lemmatized to 'leave', whatever its tag.
      {"a person turns left", "a/DET person/NOUN turn/VERB left/ADV"},
  };
  for (const auto& c : cases) EXPECT_EQ(tokens_of(c.caption), c.tokens) << c.caption;
}

TEST(Tokenizer, LowerCasesKeepsOriginalsDropsNonWords) {
  REQUIRE_WORDNET();
  const auto tokens = tokenizer().tokenize("A Person walks 4 steps counter-clockwise, then stops!");
  std::vector<std::string> originals, words;
  for (const auto& t : tokens) { originals.push_back(t.original); words.push_back(t.token()); }
  EXPECT_EQ(originals, (std::vector<std::string>{"A", "Person", "walks", "steps", "counterclockwise", "then", "stops"}));
  EXPECT_EQ(words, (std::vector<std::string>{"a/DET", "person/NOUN", "walk/VERB", "step/NOUN",
                                             "counterclockwise/ADV", "then/ADV", "stop/VERB"}));
}

TEST(Tokenizer, VocabularyResolvesAmbiguousLemmas) {
  REQUIRE_WORDNET();
  T2M_REQUIRE_SHARED("data/t2m-vocab/words.txt");
  // Plain rules follow spaCy's order: ing->e first, and 'swinge' is a WordNet verb.
  EXPECT_EQ(tokens_of("a man swinging his arms"), "a/DET man/NOUN swinge/VERB his/DET arm/NOUN");
  t2m::text::CaptionTokenizerConfig config;
  std::ifstream in(t2m::test::shared_path("data/t2m-vocab/words.txt"));
  for (std::string w; in >> w;) config.vocabulary.push_back(w);
  const CaptionTokenizer with_vocab(config);
  struct Case { std::string caption; std::string tokens; };
  const std::vector<Case> cases = {
      // HumanML3D's vocabulary has 'swing' but no 'swinge', 'tired' but no 'tire'.
      {"a man swinging his arms", "a/DET man/NOUN swing/VERB his/DET arm/NOUN"},
      {"the person looks tired", "the/DET person/NOUN look/VERB tired/ADJ"},
      // Known results are left alone.
      {"a man kicks with his left leg", "a/DET man/NOUN kick/VERB with/ADP his/DET left/ADJ leg/NOUN"},
  };
  for (const auto& c : cases) EXPECT_EQ(CaptionTokenizer::join(with_vocab.tokenize(c.caption)), c.tokens) << c.caption;
}

// ---------------------------------------------------------------- real HumanML3D lines

struct Agreement {
  std::size_t tokens = 0, agree = 0, lines = 0, exact = 0;
  double rate() const { return tokens ? double(agree) / double(tokens) : 0.0; }
};

void compare(const std::string& caption, const std::string& expected, Agreement& a) {
  std::vector<std::string> ours, ref;
  std::istringstream o(tokens_of(caption)), r(expected);
  for (std::string t; o >> t;) ours.push_back(t);
  for (std::string t; r >> t;) ref.push_back(t);
  ++a.lines;
  a.tokens += ref.size();
  if (ours == ref) ++a.exact;
  if (ours.size() == ref.size())
    for (std::size_t i = 0; i < ref.size(); ++i) a.agree += ours[i] == ref[i];
  EXPECT_EQ(CaptionTokenizer::join(tokenizer().tokenize(caption)), expected) << caption;
}

TEST(TokenizerRealData, HumanML3DText000000) {
  REQUIRE_WORDNET();
  T2M_REQUIRE_SHARED("data/humanml3d/texts/000000.txt");
  std::ifstream in(t2m::test::shared_path("data/humanml3d/texts/000000.txt"));
  Agreement a;
  for (std::string line; std::getline(in, line);) {
    const auto h1 = line.find('#'), h2 = line.find('#', h1 + 1);
    ASSERT_NE(h2, std::string::npos) << line;
    compare(line.substr(0, h1), line.substr(h1 + 1, h2 - h1 - 1), a);
  }
  EXPECT_EQ(a.lines, 4u);
  EXPECT_EQ(a.exact, a.lines);
  std::cout << "[ real 000000.txt ] tokens " << a.agree << "/" << a.tokens << " lines " << a.exact << "/"
            << a.lines << "\n";
}

TEST(TokenizerRealData, OfficialExampleAndPublicQuotes) {
  REQUIRE_WORDNET();
  Agreement a;
  // The line-format example of docs/official_t2m.md §5.2 (= texts/000000.txt line 1).
  compare("a man kicks something or someone with his left leg.",
          "a/DET man/NOUN kick/VERB something/PRON or/CCONJ someone/PRON with/ADP his/DET left/ADJ leg/NOUN", a);
  // Real HumanML3D lines as quoted in public documentation of the dataset (texts/012314.txt in a
  // tutorial; four lines of one file in a README): real spaCy output, not written by us.
  const std::vector<std::pair<std::string, std::string>> quoted = {
      {"a person appears to be playing tennis and shoots the ball with the racket in his right hand",
       "a/DET person/NOUN appear/VERB to/PART be/AUX play/VERB tennis/NOUN and/CCONJ shoot/VERB the/DET "
       "ball/NOUN with/ADP the/DET racket/NOUN in/ADP his/DET right/ADJ hand/NOUN"},
      {"walking sideways and almost falling.", "walk/VERB sideways/ADV and/CCONJ almost/ADV fall/VERB"},
      {"a person lunges and hits something, then backing up.",
       "a/DET person/NOUN lunge/VERB and/CCONJ hit/VERB something/PRON then/ADV back/VERB up/ADP"},
      {"a man full-body sideways jumps to his left.",
       "a/DET man/NOUN fullbody/NOUN sideways/ADV jump/VERB to/ADP his/DET left/NOUN"},
      {"a person jumps straight to the left.", "a/DET person/NOUN jump/VERB straight/ADV to/ADP the/DET left/NOUN"},
      {"a person jumps sideways to the left", "a/DET person/NOUN jump/VERB sideways/ADV to/ADP the/DET left/NOUN"},
      {"a person jump hop to the right", "a/DET person/NOUN jump/NOUN hop/NOUN to/ADP the/DET right/NOUN"},
  };
  for (const auto& [caption, expected] : quoted) compare(caption, expected, a);
  std::cout << "[ real example + quoted ] tokens " << a.agree << "/" << a.tokens << " lines " << a.exact << "/"
            << a.lines << "\n";
}

// ---------------------------------------------------------------- written reference lines
// NOT real outputs: written by us from knowledge of what spaCy 2.3 en_core_web_sm produces for
// typical motion captions (and tuned against, so the agreement is optimistic). Reported apart.

TEST(TokenizerWrittenReference, AgreementAtLeast95Percent) {
  REQUIRE_WORDNET();
  const std::vector<std::pair<std::string, std::string>> lines = {
    {"a person walks forward and then turns around.",
     "a/DET person/NOUN walk/VERB forward/ADV and/CCONJ then/ADV turn/VERB around/ADV"},
    {"a man is walking in a clockwise circle.",
     "a/DET man/NOUN is/AUX walk/VERB in/ADP a/DET clockwise/ADJ circle/NOUN"},
    {"the person is doing jumping jacks.",
     "the/DET person/NOUN is/AUX do/VERB jump/VERB jack/NOUN"},
    {"a person raises their right arm and waves.",
     "a/DET person/NOUN raise/VERB their/DET right/ADJ arm/NOUN and/CCONJ wave/VERB"},
    {"a person stands still and then starts running.",
     "a/DET person/NOUN stand/VERB still/ADV and/CCONJ then/ADV start/VERB run/VERB"},
    {"someone bends over to pick something up.",
     "someone/PRON bend/VERB over/ADP to/PART pick/VERB something/PRON up/ADP"},
    {"a person walks up the stairs.",
     "a/DET person/NOUN walk/VERB up/ADP the/DET stair/NOUN"},
    {"a person throws a ball with their right hand.",
     "a/DET person/NOUN throw/VERB a/DET ball/NOUN with/ADP their/DET right/ADJ hand/NOUN"},
    {"the person crouches down and then jumps forward.",
     "the/DET person/NOUN crouch/VERB down/ADP and/CCONJ then/ADV jump/VERB forward/ADV"},
    {"a person is dancing happily.",
     "a/DET person/NOUN is/AUX dance/VERB happily/ADV"},
    {"a man steps to the right.",
     "a/DET man/NOUN step/VERB to/ADP the/DET right/NOUN"},
    {"a person turns left and walks away.",
     "a/DET person/NOUN turn/VERB left/ADV and/CCONJ walk/VERB away/ADV"},
    {"he waves with his left hand.",
     "he/PRON wave/VERB with/ADP his/DET left/ADJ hand/NOUN"},
    {"a person kneels on the ground.",
     "a/DET person/NOUN kneel/VERB on/ADP the/DET ground/NOUN"},
    {"a person picks up an object from the floor.",
     "a/DET person/NOUN pick/VERB up/ADP an/DET object/NOUN from/ADP the/DET floor/NOUN"},
    {"a person jogs in place.",
     "a/DET person/NOUN jog/VERB in/ADP place/NOUN"},
    {"a person slowly walks backwards.",
     "a/DET person/NOUN slowly/ADV walk/VERB backwards/ADV"},
    {"a person does a cartwheel.",
     "a/DET person/NOUN do/VERB a/DET cartwheel/NOUN"},
    {"the person lifts both arms above their head.",
     "the/DET person/NOUN lift/VERB both/DET arm/NOUN above/ADP their/DET head/NOUN"},
    {"a person walks forward, stops, and turns around.",
     "a/DET person/NOUN walk/VERB forward/ADV stop/VERB and/CCONJ turn/VERB around/ADV"},
    {"a person takes a few steps forward.",
     "a/DET person/NOUN take/VERB a/DET few/ADJ step/NOUN forward/ADV"},
    {"a person crosses their arms.",
     "a/DET person/NOUN cross/VERB their/DET arm/NOUN"},
    {"a person runs to the left, then to the right.",
     "a/DET person/NOUN run/VERB to/ADP the/DET left/NOUN then/ADV to/ADP the/DET right/NOUN"},
    {"a man squats down and stands back up.",
     "a/DET man/NOUN squat/VERB down/ADP and/CCONJ stand/VERB back/ADV up/ADP"},
    {"a person swings a golf club.",
     "a/DET person/NOUN swing/VERB a/DET golf/NOUN club/NOUN"},
    {"a person is stretching their legs.",
     "a/DET person/NOUN is/AUX stretch/VERB their/DET leg/NOUN"},
    {"a person climbs up a ladder.",
     "a/DET person/NOUN climb/VERB up/ADP a/DET ladder/NOUN"},
    {"person walks in a straight line.",
     "person/NOUN walk/VERB in/ADP a/DET straight/ADJ line/NOUN"},
    {"a figure walks briskly.",
     "a/DET figure/NOUN walk/VERB briskly/ADV"},
    {"the person is balancing on one leg.",
     "the/DET person/NOUN is/AUX balance/VERB on/ADP one/NUM leg/NOUN"},
    {"a person hops on their left foot.",
     "a/DET person/NOUN hop/VERB on/ADP their/DET left/ADJ foot/NOUN"},
    {"someone lies down on the floor.",
     "someone/PRON lie/VERB down/ADP on/ADP the/DET floor/NOUN"},
    {"a person is clapping their hands.",
     "a/DET person/NOUN is/AUX clap/VERB their/DET hand/NOUN"},
    {"a person looks around.",
     "a/DET person/NOUN look/VERB around/ADV"},
    {"the man ran forward and stood still.",
     "the/DET man/NOUN run/VERB forward/ADV and/CCONJ stand/VERB still/ADV"},
    {"a person goes down on their knees.",
     "a/DET person/NOUN go/VERB down/ADP on/ADP their/DET knee/NOUN"},
    {"the person stomps their feet.",
     "the/DET person/NOUN stomp/VERB their/DET foot/NOUN"},
    {"a person walks slowly while holding a railing.",
     "a/DET person/NOUN walk/VERB slowly/ADV while/ADP hold/VERB a/DET railing/NOUN"},
    {"a person's arms swing back and forth.",
     "a/DET person/NOUN arm/NOUN swing/VERB back/ADV and/CCONJ forth/ADV"},
    {"a person moves their hips from side to side.",
     "a/DET person/NOUN move/VERB their/DET hip/NOUN from/ADP side/NOUN to/PART side/VERB"},
    {"the person waves both hands over their head.",
     "the/DET person/NOUN wave/VERB both/DET hand/NOUN over/ADP their/DET head/NOUN"},
    {"a person kicks twice with the right leg.",
     "a/DET person/NOUN kick/VERB twice/ADV with/ADP the/DET right/ADJ leg/NOUN"},
    {"a person walks to a chair and sits down.",
     "a/DET person/NOUN walk/VERB to/ADP a/DET chair/NOUN and/CCONJ sit/VERB down/ADP"},
    {"a person is pacing back and forth.",
     "a/DET person/NOUN is/AUX pace/VERB back/ADV and/CCONJ forth/ADV"},
    {"the person bends down and touches their toes.",
     "the/DET person/NOUN bend/VERB down/ADP and/CCONJ touch/VERB their/DET toe/NOUN"},
    {"a person stumbles and almost falls.",
     "a/DET person/NOUN stumble/VERB and/CCONJ almost/ADV fall/VERB"},
    {"a person walks diagonally to the left.",
     "a/DET person/NOUN walk/VERB diagonally/ADV to/ADP the/DET left/NOUN"},
    {"a person rotates their arms in a circular motion.",
     "a/DET person/NOUN rotate/VERB their/DET arm/NOUN in/ADP a/DET circular/ADJ motion/NOUN"},
    {"the person can't keep their balance.",
     "the/DET person/NOUN ca/AUX keep/VERB their/DET balance/NOUN"},
    {"a person jumps over an obstacle.",
     "a/DET person/NOUN jump/VERB over/ADP an/DET obstacle/NOUN"},
    {"A person is walking forwards.",
     "a/DET person/NOUN is/AUX walk/VERB forwards/ADV"},
    {"a person walks four steps forward.",
     "a/DET person/NOUN walk/VERB four/NUM step/NOUN forward/ADV"},
    {"human slowly goes forward",
     "human/NOUN slowly/ADV go/VERB forward/ADV"},
    {"a man lifts his right hand to his face and then lowers it.",
     "a/DET man/NOUN lift/VERB his/DET right/ADJ hand/NOUN to/ADP his/DET face/NOUN and/CCONJ then/ADV lower/VERB it/PRON"},
    {"the person is walking while looking at their phone.",
     "the/DET person/NOUN is/AUX walk/VERB while/ADP look/VERB at/ADP their/DET phone/NOUN"},
    {"a person throws something with their left hand.",
     "a/DET person/NOUN throw/VERB something/PRON with/ADP their/DET left/ADJ hand/NOUN"},
    {"someone walks up a flight of stairs.",
     "someone/PRON walk/VERB up/ADP a/DET flight/NOUN of/ADP stair/NOUN"},
    {"a person walks in a counterclockwise circle.",
     "a/DET person/NOUN walk/VERB in/ADP a/DET counterclockwise/ADJ circle/NOUN"},
    {"the man sits on the chair and crosses his legs.",
     "the/DET man/NOUN sit/VERB on/ADP the/DET chair/NOUN and/CCONJ cross/VERB his/DET leg/NOUN"},
    {"a person runs forward and jumps over something.",
     "a/DET person/NOUN run/VERB forward/ADV and/CCONJ jump/VERB over/ADP something/PRON"},
    {"a man walks forward, turns to his left and walks back.",
     "a/DET man/NOUN walk/VERB forward/ADV turn/VERB to/ADP his/DET left/NOUN and/CCONJ walk/VERB back/ADV"},
    {"a person raises both arms up and then puts them down.",
     "a/DET person/NOUN raise/VERB both/DET arm/NOUN up/ADP and/CCONJ then/ADV put/VERB them/PRON down/ADP"},
    {"the person steps back with their right foot.",
     "the/DET person/NOUN step/VERB back/ADV with/ADP their/DET right/ADJ foot/NOUN"},
    {"a person is boxing.",
     "a/DET person/NOUN is/AUX box/VERB"},
    {"a person walks like a zombie.",
     "a/DET person/NOUN walk/VERB like/ADP a/DET zombie/NOUN"},
    {"the person is swimming.",
     "the/DET person/NOUN is/AUX swim/VERB"},
    {"a person gets up from the ground.",
     "a/DET person/NOUN get/VERB up/ADP from/ADP the/DET ground/NOUN"},
    {"a person bends their knees and jumps.",
     "a/DET person/NOUN bend/VERB their/DET knee/NOUN and/CCONJ jump/VERB"},
    {"a person walks with their hands on their hips.",
     "a/DET person/NOUN walk/VERB with/ADP their/DET hand/NOUN on/ADP their/DET hip/NOUN"},
    {"a person kicks a ball with the left foot.",
     "a/DET person/NOUN kick/VERB a/DET ball/NOUN with/ADP the/DET left/ADJ foot/NOUN"},
    {"the man waves his right hand back and forth.",
     "the/DET man/NOUN wave/VERB his/DET right/ADJ hand/NOUN back/ADV and/CCONJ forth/ADV"},
    {"a person spins around quickly.",
     "a/DET person/NOUN spin/VERB around/ADV quickly/ADV"},
    {"a person walks and then stops.",
     "a/DET person/NOUN walk/VERB and/CCONJ then/ADV stop/VERB"},
    {"a person leans forward and stretches.",
     "a/DET person/NOUN lean/VERB forward/ADV and/CCONJ stretch/VERB"},
    {"person is running in a circle.",
     "person/NOUN is/AUX run/VERB in/ADP a/DET circle/NOUN"},
    {"a person walks sideways to the right.",
     "a/DET person/NOUN walk/VERB sideways/ADV to/ADP the/DET right/NOUN"},
    {"a person jumps on one foot.",
     "a/DET person/NOUN jump/VERB on/ADP one/NUM foot/NOUN"},
    {"a man rubs his hands together.",
     "a/DET man/NOUN rub/VERB his/DET hand/NOUN together/ADV"},
    {"a person drinks from a cup.",
     "a/DET person/NOUN drink/VERB from/ADP a/DET cup/NOUN"},
    {"the person is scratching their head.",
     "the/DET person/NOUN is/AUX scratch/VERB their/DET head/NOUN"},
    // Written after the rules above were settled (first score 97.8%, not tuned line by line).
    {"a person walks forward then sits down on the ground.",
     "a/DET person/NOUN walk/VERB forward/ADV then/ADV sit/VERB down/ADP on/ADP the/DET ground/NOUN"},
    {"a man holds his arms out and spins in a circle.",
     "a/DET man/NOUN hold/VERB his/DET arm/NOUN out/ADP and/CCONJ spin/VERB in/ADP a/DET circle/NOUN"},
    {"someone is playing the violin.",
     "someone/PRON is/AUX play/VERB the/DET violin/NOUN"},
    {"the person is shuffling their feet side to side.",
     "the/DET person/NOUN is/AUX shuffle/VERB their/DET foot/NOUN side/NOUN to/PART side/VERB"},
    {"a person walks up to something and picks it up.",
     "a/DET person/NOUN walk/VERB up/ADP to/ADP something/PRON and/CCONJ pick/VERB it/PRON up/ADP"},
    {"a person steps forward with their left foot and punches with their right hand.",
     "a/DET person/NOUN step/VERB forward/ADV with/ADP their/DET left/ADJ foot/NOUN and/CCONJ punch/VERB with/ADP their/DET right/ADJ hand/NOUN"},
    {"the man is dancing like a chicken.",
     "the/DET man/NOUN is/AUX dance/VERB like/ADP a/DET chicken/NOUN"},
    {"a person hits a tennis ball with a racket.",
     "a/DET person/NOUN hit/VERB a/DET tennis/NOUN ball/NOUN with/ADP a/DET racket/NOUN"},
    {"a person throws a punch with their right arm.",
     "a/DET person/NOUN throw/VERB a/DET punch/NOUN with/ADP their/DET right/ADJ arm/NOUN"},
    {"the person walks around in a circle.",
     "the/DET person/NOUN walk/VERB around/ADV in/ADP a/DET circle/NOUN"},
    {"a person uses both hands to lift something heavy.",
     "a/DET person/NOUN use/VERB both/DET hand/NOUN to/PART lift/VERB something/PRON heavy/ADJ"},
    {"a person is sitting and then stands up.",
     "a/DET person/NOUN is/AUX sit/VERB and/CCONJ then/ADV stand/VERB up/ADP"},
    {"the figure raises its hands above its head.",
     "the/DET figure/NOUN raise/VERB its/DET hand/NOUN above/ADP its/DET head/NOUN"},
    {"a man jumps and lands on both feet.",
     "a/DET man/NOUN jump/VERB and/CCONJ land/VERB on/ADP both/DET foot/NOUN"},
    {"a person crawls on the floor.",
     "a/DET person/NOUN crawl/VERB on/ADP the/DET floor/NOUN"},
    {"a person kicks their right leg forward.",
     "a/DET person/NOUN kick/VERB their/DET right/ADJ leg/NOUN forward/ADV"},
    {"the person looks to the left and then to the right.",
     "the/DET person/NOUN look/VERB to/ADP the/DET left/NOUN and/CCONJ then/ADV to/ADP the/DET right/NOUN"},
    {"a person walks diagonally forward and to the right.",
     "a/DET person/NOUN walk/VERB diagonally/ADV forward/ADV and/CCONJ to/ADP the/DET right/NOUN"},
    {"a person is doing push ups.",
     "a/DET person/NOUN is/AUX do/VERB push/NOUN up/NOUN"},
    {"a person raises their left knee to their chest.",
     "a/DET person/NOUN raise/VERB their/DET left/ADJ knee/NOUN to/ADP their/DET chest/NOUN"},
    {"a man walks forward while swinging his arms.",
     "a/DET man/NOUN walk/VERB forward/ADV while/ADP swing/VERB his/DET arm/NOUN"},
    {"a person bends down to tie their shoe.",
     "a/DET person/NOUN bend/VERB down/ADP to/PART tie/VERB their/DET shoe/NOUN"},
    {"the person moves their arms in a swimming motion.",
     "the/DET person/NOUN move/VERB their/DET arm/NOUN in/ADP a/DET swimming/NOUN motion/NOUN"},
    {"a person is standing with their hands on their hips.",
     "a/DET person/NOUN is/AUX stand/VERB with/ADP their/DET hand/NOUN on/ADP their/DET hip/NOUN"},
    {"a person pushes something away from them.",
     "a/DET person/NOUN push/VERB something/PRON away/ADV from/ADP them/PRON"},
    {"a person runs and then slows down to a walk.",
     "a/DET person/NOUN run/VERB and/CCONJ then/ADV slow/VERB down/ADP to/ADP a/DET walk/NOUN"},
    {"a person waves their arms above their head.",
     "a/DET person/NOUN wave/VERB their/DET arm/NOUN above/ADP their/DET head/NOUN"},
    {"the person takes two steps back.",
     "the/DET person/NOUN take/VERB two/NUM step/NOUN back/ADV"},
    {"a person jumps up and down.",
     "a/DET person/NOUN jump/VERB up/ADP and/CCONJ down/ADV"},
    {"a person turns around and walks back.",
     "a/DET person/NOUN turn/VERB around/ADV and/CCONJ walk/VERB back/ADV"},
    {"a person sweeps the floor with a broom.",
     "a/DET person/NOUN sweep/VERB the/DET floor/NOUN with/ADP a/DET broom/NOUN"},
    {"the person is warming up.",
     "the/DET person/NOUN is/AUX warm/VERB up/ADP"},
    {"a person lifts a box and puts it on a shelf.",
     "a/DET person/NOUN lift/VERB a/DET box/NOUN and/CCONJ put/VERB it/PRON on/ADP a/DET shelf/NOUN"},
    {"a man is skipping rope.",
     "a/DET man/NOUN is/AUX skip/VERB rope/NOUN"},
    {"a person hops forward on one leg.",
     "a/DET person/NOUN hop/VERB forward/ADV on/ADP one/NUM leg/NOUN"},
    {"a person walks slowly and carefully.",
     "a/DET person/NOUN walk/VERB slowly/ADV and/CCONJ carefully/ADV"},
    {"the man throws the ball overhand.",
     "the/DET man/NOUN throw/VERB the/DET ball/NOUN overhand/ADV"},
    {"a person reaches out with their right hand.",
     "a/DET person/NOUN reach/VERB out/ADP with/ADP their/DET right/ADJ hand/NOUN"},
    {"someone falls down and gets back up.",
     "someone/PRON fall/VERB down/ADP and/CCONJ get/VERB back/ADV up/ADP"},
    {"a person walks in place.",
     "a/DET person/NOUN walk/VERB in/ADP place/NOUN"},
  };
  Agreement a;
  for (const auto& [caption, expected] : lines) {
    std::vector<std::string> ours, ref;
    std::istringstream o(tokens_of(caption)), r(expected);
    for (std::string t; o >> t;) ours.push_back(t);
    for (std::string t; r >> t;) ref.push_back(t);
    ++a.lines;
    a.tokens += ref.size();
    a.exact += ours == ref;
    if (ours.size() == ref.size())
      for (std::size_t i = 0; i < ref.size(); ++i) a.agree += ours[i] == ref[i];
    else
      ADD_FAILURE() << "token count differs for '" << caption << "'";
  }
  std::cout << "[ written reference ] tokens " << a.agree << "/" << a.tokens << " lines " << a.exact << "/"
            << a.lines << "\n";
  EXPECT_GE(a.rate(), 0.95);
}

}  // namespace
