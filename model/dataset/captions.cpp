#include "model/dataset/captions.h"

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <map>
#include <random>
#include <set>

#include "skeleton/error.h"

namespace t2m::dataset {
namespace {

// A verb phrase as "third person present|gerund"; {his} becomes his/her/their after the subject.
struct ContentPhrases {
  std::vector<std::string> verbs;
  bool locomotion;  // gait phrases ("with an old man's gait") fit only when the body travels
};

const std::map<std::string, ContentPhrases>& content_table() {
  static const std::map<std::string, ContentPhrases> table = {
      {"walk",
       {{"walks forward|walking forward", "walks straight ahead|walking straight ahead",
         "walks forward in a straight line|walking forward in a straight line",
         "takes several steps forward|taking several steps forward", "walks ahead|walking ahead"},
        true}},
      {"run",
       {{"runs forward|running forward", "jogs forward|jogging forward", "runs straight ahead|running straight ahead",
         "runs ahead at a steady pace|running ahead at a steady pace"},
        true}},
      {"dash",
       {{"dashes forward|dashing forward", "sprints forward|sprinting forward", "runs fast|running fast",
         "sprints ahead|sprinting ahead", "makes a short dash forward|making a short dash forward"},
        true}},
      {"walk-back",
       {{"walks backwards|walking backwards", "walks backward|walking backward",
         "steps backwards|stepping backwards", "takes several steps back|taking several steps back",
         "moves backwards on foot|moving backwards on foot"},
        true}},
      // Bandai-Namco's walk-left/right travel forward and diagonally to that side, still facing
      // forward (checked on the root trajectory).
      {"walk-left",
       {{"walks forward diagonally to the left|walking forward diagonally to the left",
         "walks forward and to the left|walking forward and to the left",
         "walks ahead while drifting to the left|walking ahead while drifting to the left",
         "walks toward the front left|walking toward the front left",
         "walks forward at an angle to the left|walking forward at an angle to the left"},
        true}},
      {"walk-right",
       {{"walks forward diagonally to the right|walking forward diagonally to the right",
         "walks forward and to the right|walking forward and to the right",
         "walks ahead while drifting to the right|walking ahead while drifting to the right",
         "walks toward the front right|walking toward the front right",
         "walks forward at an angle to the right|walking forward at an angle to the right"},
        true}},
      {"walk-turn-left",
       {{"walks forward and turns left|walking forward and turning left",
         "walks and turns to the left|walking and turning to the left",
         "walks forward then makes a left turn|walking forward then making a left turn",
         "turns left while walking|turning left while walking",
         "walks in a curve to the left|walking in a curve to the left"},
        true}},
      {"walk-turn-right",
       {{"walks forward and turns right|walking forward and turning right",
         "walks and turns to the right|walking and turning to the right",
         "walks forward then makes a right turn|walking forward then making a right turn",
         "turns right while walking|turning right while walking",
         "walks in a curve to the right|walking in a curve to the right"},
        true}},
      {"wave-left-hand",
       {{"waves with the left hand|waving with the left hand", "waves {his} left hand|waving {his} left hand",
         "raises the left hand and waves|raising the left hand and waving",
         "waves the left arm in the air|waving the left arm in the air"},
        false}},
      {"wave-right-hand",
       {{"waves with the right hand|waving with the right hand", "waves {his} right hand|waving {his} right hand",
         "raises the right hand and waves|raising the right hand and waving",
         "waves the right arm in the air|waving the right arm in the air"},
        false}},
      {"wave-both-hands",
       {{"waves with both hands|waving with both hands", "waves both hands|waving both hands",
         "raises both arms and waves|raising both arms and waving",
         "waves both arms above the head|waving both arms above the head"},
        false}},
      {"raise-up-left-hand",
       {{"raises the left hand|raising the left hand", "raises {his} left arm up|raising {his} left arm up",
         "lifts the left hand up high|lifting the left hand up high",
         "puts the left hand up in the air|putting the left hand up in the air"},
        false}},
      {"raise-up-right-hand",
       {{"raises the right hand|raising the right hand", "raises {his} right arm up|raising {his} right arm up",
         "lifts the right hand up high|lifting the right hand up high",
         "puts the right hand up in the air|putting the right hand up in the air"},
        false}},
      {"raise-up-both-hands",
       {{"raises both hands|raising both hands", "raises both arms up|raising both arms up",
         "lifts both hands above the head|lifting both hands above the head",
         "puts both arms up in the air|putting both arms up in the air"},
        false}},
      {"bow",
       {{"bows|bowing", "bows deeply|bowing deeply", "bends forward at the waist in a bow|bending forward at the waist in a bow",
         "takes a bow|taking a bow", "bows {his} head and upper body|bowing {his} head and upper body"},
        false}},
      {"bye",
       {{"waves goodbye|waving goodbye", "waves a hand to say goodbye|waving a hand to say goodbye",
         "says goodbye with a wave of the hand|saying goodbye with a wave of the hand",
         "raises a hand and waves goodbye|raising a hand and waving goodbye"},
        false}},
      {"byebye",
       {{"waves goodbye|waving goodbye", "waves goodbye several times|waving goodbye several times",
         "waves a hand back and forth to say goodbye|waving a hand back and forth to say goodbye",
         "keeps waving goodbye|waving goodbye again and again"},
        false}},
      {"guide",
       {{"gestures with the hand to show the way|gesturing with the hand to show the way",
         "guides someone with a sweep of the arm|guiding someone with a sweep of the arm",
         "points the way with an open hand|pointing the way with an open hand",
         "shows someone where to go with the arm|showing someone where to go with the arm"},
        false}},
      {"respond",
       {{"responds to someone|responding to someone", "reacts to someone calling|reacting to someone calling",
         "answers someone with a gesture|answering someone with a gesture",
         "replies to someone with a small gesture|replying to someone with a small gesture"},
        false}},
      {"call",
       {{"calls out to someone|calling out to someone", "calls someone over|calling someone over",
         "beckons someone to come over|beckoning someone to come over",
         "waves someone over with the hand|waving someone over with the hand"},
        false}},
      {"punch",
       {{"punches forward|punching forward", "throws a punch|throwing a punch", "throws several punches|throwing several punches",
         "punches with the fists|punching with the fists"},
        false}},
      {"kick",
       {{"kicks forward|kicking forward", "kicks with the leg|kicking with the leg", "does a kick|doing a kick",
         "kicks out with one leg|kicking out with one leg"},
        false}},
      {"slash",
       {{"slashes with a sword|slashing with a sword", "swings a sword|swinging a sword",
         "makes slashing motions with the arms|making slashing motions with the arms",
         "cuts through the air with a blade|cutting through the air with a blade"},
        false}},
      {"dance-long",
       {{"dances|dancing", "performs a dance|performing a dance", "dances around energetically|dancing around energetically",
         "dances while moving the arms|dancing while moving the arms", "does a dance routine|doing a dance routine"},
        false}},
      {"dance-short",
       {{"dances|dancing", "performs a short dance|performing a short dance",
         "dances while moving the arms|dancing while moving the arms", "does a dance routine|doing a dance routine"},
        false}},
  };
  return table;
}

// The wider phrasing of CaptionConfig::varied_captions: more verb phrases, and clauses that leave
// the motion as it is. None of them is a phrase of tools/everyday_sentences.tsv ("strolls", "veers",
// "backs up", "a few steps", "across the room", "to ask a question", "hello", ...): that check keeps
// measuring what the training text does not hold.
struct VariedPhrases {
  std::vector<std::string> verbs;
  std::vector<std::string> clauses;
};

const VariedPhrases& varied_phrases(const std::string& content) {
  static const std::vector<std::string> forward_clauses = {
      "for a while", "for several meters", "for a short while", "down the street", "on a flat floor",
      "without stopping", "toward the door", "to get somewhere", "to reach the other side"};
  static const std::vector<std::string> diagonal_clauses = {
      "for several meters", "without turning the body", "while facing forward", "for a short while",
      "without stopping"};
  static const std::vector<std::string> turn_clauses = {"without stopping", "in one smooth motion",
                                                        "after a short walk", "at the end of the path"};
  static const std::vector<std::string> wave_clauses = {"in greeting", "to greet someone", "to someone nearby",
                                                        "while standing still", "while standing in place",
                                                        "to someone in the distance"};
  static const std::vector<std::string> raise_clauses = {"while standing still", "while standing in place",
                                                         "as if volunteering", "to be noticed", "for a moment"};
  static const std::map<std::string, VariedPhrases> table = {
      {"walk",
       {{"walks straight forward|walking straight forward", "moves forward on foot|moving forward on foot",
         "paces forward|pacing forward", "steps forward one foot after the other|stepping forward one foot after the other",
         "goes forward at walking speed|going forward at walking speed"},
        forward_clauses}},
      {"run",
       {{"runs|running", "jogs ahead|jogging ahead", "runs forward at speed|running forward at speed",
         "breaks into a run|breaking into a run", "races forward|racing forward",
         "runs in a straight line|running in a straight line"},
        forward_clauses}},
      {"dash",
       {{"bursts forward at full speed|bursting forward at full speed", "races ahead|racing ahead",
         "bursts into a sprint|bursting into a sprint", "sprints|sprinting"},
        forward_clauses}},
      {"walk-back",
       {{"walks back|walking back", "moves backward step by step|moving backward step by step",
         "steps away backwards|stepping away backwards", "goes backwards|going backwards",
         "treads backwards|treading backwards"},
        {"for several meters", "without turning the body", "away from something", "without looking behind"}}},
      {"walk-left",
       {{"walks diagonally to the left|walking diagonally to the left",
         "moves diagonally forward and left|moving diagonally forward and left",
         "walks at a diagonal to the left|walking at a diagonal to the left",
         "walks forward while shifting to the left|walking forward while shifting to the left",
         "walks ahead toward the left|walking ahead toward the left"},
        diagonal_clauses}},
      {"walk-right",
       {{"walks diagonally to the right|walking diagonally to the right",
         "moves diagonally forward and right|moving diagonally forward and right",
         "walks at a diagonal to the right|walking at a diagonal to the right",
         "walks forward while shifting to the right|walking forward while shifting to the right",
         "walks ahead toward the right|walking ahead toward the right"},
        diagonal_clauses}},
      {"walk-turn-left",
       {{"walks forward and turns to the left|walking forward and turning to the left",
         "walks then changes direction to the left|walking then changing direction to the left",
         "walks forward then goes left|walking forward then going left",
         "walks and steers to the left|walking and steering to the left",
         "walks forward and swings around to the left|walking forward and swinging around to the left"},
        turn_clauses}},
      {"walk-turn-right",
       {{"walks forward and turns to the right|walking forward and turning to the right",
         "walks then changes direction to the right|walking then changing direction to the right",
         "walks forward then goes right|walking forward then going right",
         "walks and steers to the right|walking and steering to the right",
         "walks forward and swings around to the right|walking forward and swinging around to the right"},
        turn_clauses}},
      {"wave-left-hand",
       {{"waves the left hand from side to side|waving the left hand from side to side",
         "swings the raised left hand back and forth|swinging the raised left hand back and forth",
         "moves the left hand back and forth in a wave|moving the left hand back and forth in a wave",
         "waves the left hand over and over|waving the left hand over and over",
         "gives a wave with the left hand|giving a wave with the left hand"},
        wave_clauses}},
      {"wave-right-hand",
       {{"waves the right hand from side to side|waving the right hand from side to side",
         "swings the raised right hand back and forth|swinging the raised right hand back and forth",
         "moves the right hand back and forth in a wave|moving the right hand back and forth in a wave",
         "waves the right hand over and over|waving the right hand over and over",
         "gives a wave with the right hand|giving a wave with the right hand"},
        wave_clauses}},
      {"wave-both-hands",
       {{"waves both arms back and forth|waving both arms back and forth",
         "gives a wave with both hands|giving a wave with both hands",
         "swings both raised arms from side to side|swinging both raised arms from side to side",
         "waves both hands over and over|waving both hands over and over"},
        wave_clauses}},
      {"raise-up-left-hand",
       {{"lifts the left arm|lifting the left arm", "raises the left arm straight up|raising the left arm straight up",
         "brings the left hand up|bringing the left hand up", "sticks the left hand up|sticking the left hand up"},
        raise_clauses}},
      {"raise-up-right-hand",
       {{"lifts the right arm|lifting the right arm", "raises the right arm straight up|raising the right arm straight up",
         "brings the right hand up|bringing the right hand up", "sticks the right hand up|sticking the right hand up"},
        raise_clauses}},
      {"raise-up-both-hands",
       {{"lifts both arms|lifting both arms", "raises both arms straight up|raising both arms straight up",
         "brings both hands up|bringing both hands up", "sticks both hands up|sticking both hands up"},
        raise_clauses}},
      {"bow",
       {{"bends over in a bow|bending over in a bow", "bows politely|bowing politely",
         "leans forward to bow|leaning forward to bow", "gives a bow|giving a bow"},
        {"to greet someone", "to show respect", "in thanks"}}},
      {"bye",
       {{"waves farewell|waving farewell", "waves to say bye|waving to say bye"},
        {"to a friend", "while standing still", "to someone leaving"}}},
      {"byebye",
       {{"waves farewell|waving farewell", "waves to say bye|waving to say bye"},
        {"to a friend", "while standing still", "to someone leaving"}}},
  };
  static const VariedPhrases none;
  const auto it = table.find(content);
  return it == table.end() ? none : it->second;
}

struct StylePhrases {
  std::vector<std::string> adverbs;   // "happily"
  std::vector<std::string> manners;   // "in a happy way"
  std::vector<std::string> gaits;     // only with locomotion: "with an old man's gait"
  std::vector<std::string> subjects;  // "a happy person"
};

const std::map<std::string, StylePhrases>& style_table() {
  static const std::map<std::string, StylePhrases> table = [] {
    std::map<std::string, StylePhrases> t;
    t["normal"] = {};
    t["happy"] = {{"happily", "cheerfully", "joyfully"},
                  {"in a happy way", "in a cheerful mood", "in a joyful manner"},
                  {"with a bounce in the step"},
                  {"a happy person", "a cheerful man", "a happy man"}};
    t["sad"] = {{"sadly", "gloomily"},
                {"in a sad way", "with drooping shoulders", "as if feeling sad", "in a depressed manner"},
                {"with heavy sad steps"},
                {"a sad person", "a sad man", "a depressed person"}};
    t["angry"] = {{"angrily", "furiously"},
                  {"in an angry way", "in an angry manner", "as if annoyed"},
                  {"with heavy angry steps"},
                  {"an angry person", "an angry man", "a furious person"}};
    t["proud"] = {{"proudly", "confidently"},
                  {"with the chest out", "in a proud way", "with a proud posture"},
                  {"with long confident strides"},
                  {"a proud person", "a proud man", "a confident person"}};
    t["not-confident"] = {{"timidly", "hesitantly", "nervously"},
                          {"without confidence", "in an unsure way", "in a timid manner", "with a shy posture"},
                          {"with small hesitant steps"},
                          {"a shy person", "a timid person", "an insecure man"}};
    t["masculine"] = {{"boldly", "firmly"},
                      {"in a masculine way", "in a manly manner", "with a masculine posture"},
                      {"with a wide masculine stride"},
                      {"a manly person", "a tough man"}};
    t["feminine"] = {{"gracefully", "elegantly"},
                     {"in a feminine way", "in a feminine manner", "in a ladylike manner", "with feminine grace"},
                     {"with light graceful steps"},
                     {"a graceful person", "an elegant person"}};
    t["childish"] = {{"playfully"},
                     {"like a child", "in a childish way", "like a little kid"},
                     {"with small childish steps"},
                     {"a child", "a little kid", "a playful child"}};
    t["old"] = {{"slowly", "feebly"},
                {"like an old man", "like an elderly person", "in the manner of an elderly person"},
                {"with an old man's gait", "with a slow shuffling gait"},
                {"an old man", "an elderly person", "an old person"}};
    t["tired"] = {{"wearily", "sluggishly", "lethargically"},
                  {"in a tired way", "as if exhausted", "like someone who is exhausted", "with a slouched posture"},
                  {"dragging the feet"},
                  {"a tired person", "an exhausted man", "a worn out person"}};
    t["active"] = {{"energetically", "vigorously", "briskly"},
                   {"in an energetic way", "full of energy", "with lots of energy"},
                   {"with quick lively steps"},
                   {"an energetic person", "an active person", "a lively man"}};
    t["musical"] = {{"rhythmically", "theatrically"},
                    {"as if in a musical", "in a theatrical way", "like a musical performer",
                     "with exaggerated theatrical moves"},
                    {"with rhythmic dancing steps"},
                    {"a performer", "a musical actor"}};
    t["giant"] = {{"heavily", "ponderously"},
                  {"like a giant", "like a huge heavy giant", "in the manner of a giant"},
                  {"with heavy stomping steps"},
                  {"a giant", "a huge heavy person"}};
    t["chimpira"] = {{"menacingly", "arrogantly"},
                     {"like a thug", "like a street punk", "in a thuggish way"},
                     {"with a swagger"},
                     {"a thug", "a street punk", "a delinquent"}};
    t["youthful"] = {{"lightly", "nimbly"},
                     {"in a youthful way", "like a young person", "with youthful energy"},
                     {"with light springy steps"},
                     {"a young person", "a young man", "a youthful person"}};
    t["masculinity"] = t["masculine"];
    t["elderly"] = t["old"];
    t["exhausted"] = t["tired"];
    t["children"] = t["childish"];
    return t;
  }();
  return table;
}

const std::vector<std::string>& neutral_subjects() {
  // Weighted as HumanML3D's annotators use them: mostly "a person".
  static const std::vector<std::string> s = {"a person", "a person", "a person", "a person", "someone", "someone",
                                             "a man",    "a man",    "the person", "the man", "a human"};
  return s;
}

const std::vector<std::string>& varied_subjects() {
  static const std::vector<std::string> s = [] {
    std::vector<std::string> v = neutral_subjects();
    for (const char* w : {"a woman", "the woman", "a boy", "a lady", "he", "she"}) v.emplace_back(w);
    return v;
  }();
  return s;
}

// Sentence shapes. S neutral subject, T style subject, V present, G gerund, A adverb, M manner.
enum class Shape { SV, SVM, SVA, SAV, TV, SisGM, SisGA, TisG, MSV, SisG };

std::string pick(std::mt19937_64& rng, const std::vector<std::string>& v) { return v[rng() % v.size()]; }

// Fisher-Yates with the raw engine: std::shuffle's algorithm differs between standard libraries,
// and the captions must be the same everywhere for a seed.
template <typename T>
void shuffle_in_place(std::vector<T>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng() % i]);
}

std::string possessive_for(const std::string& subject) {
  const auto ends = [&](const std::string& w) {
    return subject.size() >= w.size() && subject.compare(subject.size() - w.size(), w.size(), w) == 0;
  };
  if (ends(" man")) return "his";
  if (ends(" woman") || ends(" lady") || subject == "she") return "her";
  if (ends(" boy") || subject == "he") return "his";
  return "their";
}

std::string fill(std::string phrase, const std::string& subject) {
  const std::string key = "{his}";
  for (auto p = phrase.find(key); p != std::string::npos; p = phrase.find(key))
    phrase.replace(p, key.size(), possessive_for(subject));
  return phrase;
}

const StylePhrases& style_phrases(const std::string& style) {
  const auto it = style_table().find(style);
  if (it == style_table().end()) fail("", "style", "no captions for style '" + style + "'");
  return it->second;
}

}  // namespace

bool known_content(const std::string& content) { return content_table().count(content) != 0; }
bool known_style(const std::string& style) { return style_table().count(style) != 0; }

std::vector<std::string> generate_captions(const std::string& content, const std::string& style,
                                           std::uint64_t seed, const CaptionConfig& config) {
  const auto cit = content_table().find(content);
  if (cit == content_table().end()) fail("", "content", "no captions for content '" + content + "'");
  const ContentPhrases& cp = cit->second;
  const StylePhrases& sp = style_phrases(style);
  if (config.min_captions < 1 || config.max_captions < config.min_captions)
    fail("", "captions", "need 1 <= min_captions <= max_captions");
  if (config.plain_captions < 0) fail("", "captions", "plain_captions must be >= 0");

  std::mt19937_64 rng(seed);
  const int count = config.min_captions + static_cast<int>(rng() % (config.max_captions - config.min_captions + 1));

  std::vector<std::string> manners = sp.manners;
  if (cp.locomotion) manners.insert(manners.end(), sp.gaits.begin(), sp.gaits.end());
  const bool styled = !sp.adverbs.empty();
  std::vector<Shape> shapes = styled ? std::vector<Shape>{Shape::SVM, Shape::SVA, Shape::SAV, Shape::TV,
                                                          Shape::SisGM, Shape::SisGA, Shape::TisG, Shape::MSV}
                                     : std::vector<Shape>{Shape::SV, Shape::SisG};
  std::vector<std::string> verbs = cp.verbs;
  const VariedPhrases& varied = varied_phrases(content);
  if (config.varied_captions) verbs.insert(verbs.end(), varied.verbs.begin(), varied.verbs.end());
  const std::vector<std::string>& subjects = config.varied_captions ? varied_subjects() : neutral_subjects();
  shuffle_in_place(verbs, rng);
  shuffle_in_place(shapes, rng);

  std::vector<std::string> out;
  std::set<std::string> seen;
  for (int attempt = 0; static_cast<int>(out.size()) < count && attempt < 200; ++attempt) {
    const std::string& vp = verbs[attempt % verbs.size()];
    const auto bar = vp.find('|');
    const std::string present = vp.substr(0, bar), gerund = vp.substr(bar + 1);
    const Shape shape = shapes[attempt % shapes.size()];
    const bool style_subject = shape == Shape::TV || shape == Shape::TisG;
    const std::string subject = style_subject ? pick(rng, sp.subjects) : pick(rng, subjects);
    const std::string v = fill(present, subject), g = fill(gerund, subject);
    std::string s;
    switch (shape) {
      case Shape::SV: s = subject + " " + v; break;
      case Shape::SisG: s = subject + " is " + g; break;
      case Shape::SVM: s = subject + " " + v + " " + pick(rng, manners); break;
      case Shape::SVA: s = subject + " " + v + " " + pick(rng, sp.adverbs); break;
      case Shape::SAV: s = subject + " " + pick(rng, sp.adverbs) + " " + v; break;
      case Shape::TV: s = subject + " " + v; break;
      case Shape::SisGM: s = subject + " is " + g + " " + pick(rng, manners); break;
      case Shape::SisGA: s = subject + " is " + g + " " + pick(rng, sp.adverbs); break;
      case Shape::TisG: s = subject + " is " + g; break;
      case Shape::MSV: s = pick(rng, sp.manners) + ", " + subject + " " + v; break;
    }
    if (config.varied_captions && !varied.clauses.empty() && rng() % 3 == 0) s += " " + pick(rng, varied.clauses);
    // Most annotators end with a full stop; some do not.
    if (rng() % 4 != 0) s += ".";
    if (seen.insert(s).second) out.push_back(s);
  }
  if (styled && config.plain_captions > 0 && out.size() > 1) {
    // The last captions become plain ones, from their own stream so the styled ones stay as they were.
    const std::size_t plain = std::min(static_cast<std::size_t>(config.plain_captions), out.size() - 1);
    std::mt19937_64 prng(seed ^ 0x706c61696e636170ull);  // "plaincap"
    std::vector<std::string> pverbs = cp.verbs;
    if (config.varied_captions) pverbs.insert(pverbs.end(), varied.verbs.begin(), varied.verbs.end());
    shuffle_in_place(pverbs, prng);
    std::set<std::string> kept(out.begin(), out.end() - static_cast<std::ptrdiff_t>(plain));
    std::size_t made = 0;
    for (int attempt = 0; made < plain && attempt < 200; ++attempt) {
      const std::string& vp = pverbs[attempt % pverbs.size()];
      const auto bar = vp.find('|');
      const std::string subject = pick(prng, subjects);
      std::string s = prng() % 2 == 0 ? subject + " " + fill(vp.substr(0, bar), subject)
                                      : subject + " is " + fill(vp.substr(bar + 1), subject);
      if (config.varied_captions && !varied.clauses.empty() && prng() % 3 == 0) s += " " + pick(prng, varied.clauses);
      if (prng() % 4 != 0) s += ".";
      if (!kept.insert(s).second) continue;
      out[out.size() - plain + made] = s;
      ++made;
    }
  }
  return out;
}

std::string swap_left_right(const std::string& caption) {
  static const std::map<std::string, std::string> swaps = {
      {"left", "right"}, {"right", "left"}, {"clockwise", "counterclockwise"},
      {"counterclockwise", "clockwise"}, {"anticlockwise", "clockwise"}};
  std::string out;
  std::size_t i = 0;
  while (i < caption.size()) {
    if (!std::isalpha(static_cast<unsigned char>(caption[i]))) {
      out += caption[i++];
      continue;
    }
    std::size_t j = i;
    while (j < caption.size() && std::isalpha(static_cast<unsigned char>(caption[j]))) ++j;
    const std::string word = caption.substr(i, j - i);
    std::string lower = word;
    for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const auto it = swaps.find(lower);
    if (it == swaps.end()) {
      out += word;
    } else {
      std::string rep = it->second;
      if (std::isupper(static_cast<unsigned char>(word[0])))
        rep[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(rep[0])));
      out += rep;
    }
    i = j;
  }
  return out;
}

std::uint64_t clip_seed(std::uint64_t build_seed, const std::string& clip_key) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  for (unsigned char c : clip_key) h = (h ^ c) * 1099511628211ull;
  std::uint64_t z = h ^ (build_seed + 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;  // splitmix64 finaliser
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace t2m::dataset
