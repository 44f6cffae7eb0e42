#include "model/text/pos_tagger.h"

#include <algorithm>
#include <unordered_map>

#include "model/text/word_splitter.h"

namespace t2m::text {
namespace {

// How a closed-class word is resolved. Plain kinds have one tag; the others depend on context.
enum class Closed {
  None, Det, Pron, Adp, Adv, Aux, Modal, Cconj, Num, Part, Intj, Adj,
  That, Her, One, To, Do, Have, Particle, Side, Back, There, Degree,
};

const std::unordered_map<std::string, Closed>& closed_words() {
  static const std::unordered_map<std::string, Closed> table = [] {
    std::unordered_map<std::string, Closed> t;
    auto add = [&](Closed kind, std::initializer_list<const char*> words) {
      for (const char* w : words) t[w] = kind;
    };
    // spaCy 2.x maps PRP$ to DET, so possessives sit with the determiners ("his/DET").
    add(Closed::Det, {"a", "an", "the", "this", "these", "those", "his", "its", "their", "my",
                      "your", "our", "each", "every", "some", "any", "no", "another", "both",
                      "all", "either", "neither", "which", "whose", "whatever", "whichever"});
    add(Closed::Pron, {"i", "me", "you", "he", "him", "she", "it", "we", "us", "they", "them",
                       "myself", "yourself", "himself", "herself", "itself", "ourselves",
                       "yourselves", "themselves", "themself", "oneself", "someone", "somebody",
                       "something", "anyone", "anybody", "anything", "everyone", "everybody",
                       "everything", "noone", "nobody", "nothing", "who", "whom", "what",
                       "whoever", "mine", "yours", "hers", "ours", "theirs"});
    // Penn IN (prepositions and subordinators alike) is ADP in spaCy 2.x; RP particles too.
    add(Closed::Adp, {"of", "with", "in", "on", "at", "from", "by", "for", "into", "onto", "up",
                      "down", "out", "off", "over", "through", "across", "under", "above",
                      "below", "beneath", "underneath", "between", "among", "amongst",
                      "against", "toward", "towards", "upon", "within", "without", "near",
                      "beside", "besides", "despite", "during", "per", "via", "like", "than",
                      "as", "while", "whilst", "if", "because", "before", "after", "until",
                      "till", "though", "although", "whether", "unless", "since", "except",
                      "throughout", "past", "unto", "amid"});
    // Adverbs that are particles after a verb but prepositions before a noun phrase.
    add(Closed::Particle, {"around", "away", "along", "about", "aside", "apart", "ahead",
                           "behind", "inside", "outside", "round", "forth", "together"});
    add(Closed::Adv, {"then", "also", "again", "very", "just", "only", "even", "almost",
                      "quite", "rather", "really", "too", "so", "how", "when", "where", "why",
                      "here", "now", "once", "twice", "ever", "never", "always", "often",
                      "sometimes", "already", "soon", "later", "yet", "else", "instead",
                      "somewhat", "slightly", "barely", "nearly", "maybe", "perhaps",
                      "anywhere", "somewhere", "everywhere", "nowhere"});
    add(Closed::Aux, {"am", "is", "are", "was", "were", "be", "been", "being"});
    add(Closed::Modal, {"can", "could", "will", "would", "shall", "should", "may", "might",
                        "must", "ca", "wo", "sha"});
    add(Closed::Cconj, {"and", "or", "but", "nor", "plus"});
    add(Closed::Num, {"zero", "two", "three", "four", "five", "six", "seven", "eight", "nine",
                      "ten", "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen",
                      "seventeen", "eighteen", "nineteen", "twenty", "thirty", "forty", "fifty",
                      "sixty", "seventy", "eighty", "ninety", "hundred", "thousand", "million"});
    add(Closed::Part, {"not", "nt"});
    add(Closed::Intj, {"hello", "hi", "hey", "bye", "goodbye", "yes", "yeah", "ok", "okay", "oh",
                       "wow", "ah", "oops", "hooray", "yay", "um", "uh", "please"});
    add(Closed::Adj, {"other", "such", "same", "own", "few", "several", "many", "much"});
    add(Closed::That, {"that"});
    add(Closed::Her, {"her"});
    add(Closed::One, {"one"});
    add(Closed::To, {"to"});
    add(Closed::Do, {"do", "does", "did"});
    add(Closed::Have, {"have", "has", "had"});
    add(Closed::Side, {"left", "right"});
    add(Closed::Back, {"back"});
    add(Closed::There, {"there"});
    add(Closed::Degree, {"more", "most", "less", "least"});
    return t;
  }();
  return table;
}

bool ends_with(const std::string& s, const char* suffix) {
  const std::string_view sv(suffix);
  return s.size() > sv.size() && s.compare(s.size() - sv.size(), sv.size(), sv) == 0;
}

// Everything the context rules need to know about one token out of context.
struct Lex {
  std::string w;
  bool punct = false, sentence_end = false, comma = false, word = false;
  Closed closed = Closed::None;
  bool noun = false, noun_plural = false;
  bool verb = false, verb_base = false, verb_s = false, verb_ing = false, verb_past = false;
  bool adj = false, adv = false;
  bool adv_lemma = false;  // an adverb as it stands ("forwards"), not an inflected verb
  int fn = 0, fv = 0, fa = 0, fr = 0;  // SemCor frequency of the noun/verb/adj/adv readings
};

Lex analyze(const std::string& w, const WordNetLexicon& lex) {
  Lex L;
  L.w = w;
  if (!is_alphabetic(w)) {
    const bool has_alnum = std::any_of(w.begin(), w.end(), [](unsigned char c) {
      return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z');
    });
    L.punct = !has_alnum;
    L.sentence_end = w == "." || w == "!" || w == "?" || w == ";" || w == "...";
    L.comma = w == "," || w == ":" || w == "-" || w == "--";
    if (w.size() >= 2 && (w[0] == '\'' || w.rfind("\xE2\x80\x99", 0) == 0)) L.closed = Closed::Part;
    return L;
  }
  L.word = true;
  const auto it = closed_words().find(w);
  if (it != closed_words().end()) L.closed = it->second;

  auto freq_of = [&](WordClass c, const std::vector<std::string>& bases) {
    int f = lex.frequency(w, c);
    for (const auto& b : bases) f = std::max(f, lex.frequency(b, c));
    return f;
  };
  const auto nb = lex.inflection_bases(w, WordClass::Noun);
  L.noun = lex.is_lemma(w, WordClass::Noun) || !nb.empty();
  L.noun_plural = !nb.empty();
  L.fn = freq_of(WordClass::Noun, nb);

  const auto vb = lex.inflection_bases(w, WordClass::Verb);
  L.verb_base = lex.is_lemma(w, WordClass::Verb);
  for (const auto& b : vb) {
    (void)b;
    if (ends_with(w, "ing")) L.verb_ing = true;
    else if (ends_with(w, "s")) L.verb_s = true;
    else L.verb_past = true;  // -ed or an irregular past form (ran, stood, left)
  }
  L.verb = L.verb_base || !vb.empty();
  L.fv = freq_of(WordClass::Verb, vb);

  const auto ab = lex.inflection_bases(w, WordClass::Adj);
  L.adj = lex.is_lemma(w, WordClass::Adj) || !ab.empty();
  L.fa = freq_of(WordClass::Adj, ab);
  L.adv_lemma = lex.is_lemma(w, WordClass::Adv);
  L.adv = L.adv_lemma || !lex.exceptions(w, WordClass::Adv).empty();
  L.fr = lex.frequency(w, WordClass::Adv);

  if (!L.noun && !L.verb && !L.adj && !L.adv && L.closed == Closed::None) {
    // Not in WordNet: guess from the ending, as a tagger's suffix features would.
    if (ends_with(w, "ly") || ends_with(w, "wards")) L.adv = L.adv_lemma = true;
    else if (ends_with(w, "ing")) L.verb = L.verb_ing = true;
    else if (ends_with(w, "ed")) L.adj = true;  // "righthanded": no verb stem in WordNet
    else {
      L.noun = true;
      L.noun_plural = ends_with(w, "s") && !ends_with(w, "ss");
    }
  }
  return L;
}

bool is_modal_or_do(const std::string& w) {
  const auto it = closed_words().find(w);
  return it != closed_words().end() && (it->second == Closed::Modal || it->second == Closed::Do);
}

bool plural_pronoun(const std::string& w) {
  return w == "they" || w == "we" || w == "you" || w == "i" || w == "them";
}

class Pass {
 public:
  Pass(const std::vector<std::string>& tokens, const WordNetLexicon& lex,
       const std::unordered_set<std::string>* vocabulary)
      : lex_(lex), vocabulary_(vocabulary) {
    for (const auto& t : tokens) lx_.push_back(analyze(t, lex));
    out_.resize(lx_.size());
  }

  std::vector<TaggedWord> run() {
    for (std::size_t i = 0; i < lx_.size(); ++i) {
      const Lex& L = lx_[i];
      out_[i].text = L.w;
      if (!L.word) {
        out_[i].upos = tag_non_word(L);
        out_[i].lemma = L.w;
        if (L.sentence_end) reset_sentence();
        else if (L.comma) { comma_ = true; np_ = Np::None; }
        if (L.w == "'s" || L.w == "\xE2\x80\x99s") np_ = Np::Det;  // possessive: "a person's arms"
        continue;
      }
      modifier_ = false;
      const Upos tag = L.closed != Closed::None ? tag_closed(i) : tag_open(i);
      out_[i].upos = tag;
      out_[i].lemma = lemma_of(i, tag);
      if (vocabulary_ && L.closed == Closed::None) prefer_known(i);
      advance(i, out_[i].upos);
    }
    return std::move(out_);
  }

 private:
  enum class Np { None, Det, Adp };  // inside a noun phrase opened by a determiner / preposition

  Upos tag_non_word(const Lex& L) const {
    if (L.closed == Closed::Part) return Upos::PART;  // 's, n't, 'll ... (dropped later anyway)
    if (L.punct) return Upos::PUNCT;
    const bool digits = std::all_of(L.w.begin(), L.w.end(), [](unsigned char c) {
      return (c >= '0' && c <= '9') || c == '.' || c == ',';
    });
    return digits ? Upos::NUM : Upos::X;
  }

  void reset_sentence() {
    prev_ = -1;
    clause_verb_ = subject_ = subject_plural_ = comma_ = false;
    np_ = Np::None;
  }

  const Lex* at(std::size_t j) const { return j < lx_.size() ? &lx_[j] : nullptr; }
  Upos prev_tag() const { return prev_ >= 0 ? out_[prev_].upos : Upos::X; }
  const std::string& prev_word() const {
    static const std::string none;
    return prev_ >= 0 ? lx_[prev_].w : none;
  }

  // Token j could head a noun phrase being built: a noun that is not more likely the main verb,
  // possibly after one more modifier ("his left upper arm").
  bool noun_head(std::size_t j, int depth = 0, bool through_participle = false) const {
    const Lex* n = at(j);
    if (!n || !n->word) return false;
    if (n->closed == Closed::Side || n->closed == Closed::Back || n->closed == Closed::Adj)
      return depth == 0 && noun_head(j + 1, 1);
    if (n->closed != Closed::None) return false;
    // Before the clause has a verb, "-s" words that can be verbs are read as the verb:
    // "a man steps", "the person waves".
    if (n->verb_s && !clause_verb_) return false;
    // Mostly an adverb ("one step forward", "stands still"): not a compound's head.
    if (n->adv && n->fr > 0 && n->fr >= n->fn) return false;
    if (n->noun && !(n->verb_s && n->fv > n->fn) && !n->verb_ing) return true;
    if (depth == 0 && n->adj && !n->verb_ing) return noun_head(j + 1, 1);
    if (depth == 0 && through_participle && n->verb_ing) return noun_head(j + 1, 1);
    return false;
  }

  // Token j starts a noun phrase (object of a preposition).
  bool np_start(std::size_t j) const {
    const Lex* n = at(j);
    if (!n) return false;
    if (!n->word) return !n->punct && !n->sentence_end && !n->comma && n->closed != Closed::Part;
    switch (n->closed) {
      case Closed::Det: case Closed::Pron: case Closed::Num: case Closed::Her: case Closed::One:
      case Closed::That: case Closed::Adj: case Closed::Degree:
        return true;
      case Closed::Side: return true;
      case Closed::None:
        if (n->adv && n->fr > 0 && n->fr >= n->fn && n->fr >= n->fa) return false;  // "bent over forward"
        return (n->noun || n->adj) && !(n->verb_s && n->fv > n->fn);
      default: return false;
    }
  }

  Upos by_frequency(const Lex& L) const {
    Upos best = Upos::NOUN;
    int f = -1;
    auto consider = [&](bool can, int freq, Upos tag) {
      if (can && freq > f) { f = freq; best = tag; }
    };
    consider(L.noun, L.fn, Upos::NOUN);
    consider(L.verb, L.fv, Upos::VERB);
    consider(L.adj, L.fa, Upos::ADJ);
    consider(L.adv, L.fr, Upos::ADV);
    return best;
  }

  Upos tag_closed(std::size_t i) {
    const Lex& L = lx_[i];
    const Lex* next = at(i + 1);
    switch (L.closed) {
      case Closed::Det: return Upos::DET;
      case Closed::Pron: return Upos::PRON;
      case Closed::Adp: return Upos::ADP;
      case Closed::Adv: return Upos::ADV;
      case Closed::Aux: case Closed::Modal: return Upos::AUX;
      case Closed::Cconj: return Upos::CCONJ;
      case Closed::Num: return Upos::NUM;
      case Closed::Part: return Upos::PART;
      case Closed::Intj: return Upos::INTJ;
      case Closed::Adj: modifier_ = noun_head(i + 1); return Upos::ADJ;
      case Closed::Degree: return noun_head(i + 1) ? Upos::ADJ : Upos::ADV;
      case Closed::Particle:
        if (np_ == Np::Det && L.noun) return Upos::NOUN;  // "half a round"
        return np_start(i + 1) ? Upos::ADP : Upos::ADV;
      case Closed::That:
        if (prev_tag() == Upos::VERB || prev_tag() == Upos::ADV) return Upos::ADP;
        return Upos::DET;
      case Closed::Her: return next && next->word && np_start(i + 1) ? Upos::DET : Upos::PRON;
      case Closed::One:
        return (np_ == Np::Det && prev_tag() != Upos::NUM) ? Upos::NOUN : Upos::NUM;
      case Closed::To:
        // Infinitival "to" (spaCy PART) before a base verb, else a preposition; "to the left".
        if (next && next->word && next->closed == Closed::Aux) return Upos::PART;
        if (next && next->word && next->closed == Closed::None && next->verb_base) return Upos::PART;
        return Upos::ADP;
      case Closed::Do: {
        if (next && (next->w == "not" || next->w == "nt" || next->w == "n't")) return Upos::AUX;
        return Upos::VERB;
      }
      case Closed::Have: {
        std::size_t j = i + 1;
        while (at(j) && at(j)->word && at(j)->closed == Closed::Adv) ++j;
        const Lex* n = at(j);
        if (n && n->word && n->closed == Closed::None && n->verb_past) return Upos::AUX;
        if (n && n->closed == Closed::Aux) return Upos::AUX;  // "has been"
        return Upos::VERB;
      }
      case Closed::There: return next && next->closed == Closed::Aux ? Upos::PRON : Upos::ADV;
      case Closed::Side:
        // "his left leg" -> ADJ, "to the left" -> NOUN, "turns left" -> ADV.
        if (noun_head(i + 1)) { modifier_ = true; return Upos::ADJ; }
        if (np_ != Np::None) return Upos::NOUN;
        if (prev_ < 0) return Upos::ADJ;
        return Upos::ADV;
      case Closed::Back:
        if (prev_tag() == Upos::PART || (prev_tag() == Upos::AUX && is_modal_or_do(prev_word())))
          return Upos::VERB;
        if (np_ == Np::Det) {
          if (noun_head(i + 1)) { modifier_ = true; return Upos::ADJ; }
          return Upos::NOUN;
        }
        return Upos::ADV;
      case Closed::None: break;
    }
    return Upos::X;
  }

  Upos tag_open(std::size_t i) {
    const Lex& L = lx_[i];
    const Upos pt = prev_tag();
    // The tag before any adverbs in between ("and almost falls", "a person slowly walks").
    int before_adv = prev_;
    while (before_adv >= 0 && out_[before_adv].upos == Upos::ADV && lx_[before_adv].w != "then") --before_adv;
    const Upos ept = before_adv >= 0 ? out_[before_adv].upos : Upos::X;
    const bool after_to = pt == Upos::PART && prev_word() == "to";
    const bool after_modal = pt == Upos::AUX && is_modal_or_do(prev_word());

    if ((after_to || after_modal) && L.verb_base) return Upos::VERB;

    // Participles: "is walking", "the standing person", "before going"; "the ceiling" is a noun.
    if (L.verb_ing) {
      if (np_ == Np::Det && L.noun && !noun_head(i + 1)) return Upos::NOUN;
      // After a determiner it modifies the noun; after a preposition it is a gerund with its own
      // complement ("while walking forward", "by stepping sideways").
      if (np_ == Np::Det && noun_head(i + 1)) modifier_ = true;
      return Upos::VERB;
    }
    if (L.verb_past && !L.verb_base) {
      if (np_ == Np::Det && L.noun && !noun_head(i + 1)) return Upos::NOUN;
      if (np_ != Np::None && noun_head(i + 1)) modifier_ = true;
      return Upos::VERB;
    }

    // Inside a noun phrase: modifiers before a head noun, then the head.
    if (np_ != Np::None) {
      if (L.adj && noun_head(i + 1, 0, true) && (!L.noun || L.fa >= L.fn)) { modifier_ = true; return Upos::ADJ; }
      if (L.noun) {
        // A noun before another noun is a compound modifier; the noun phrase stays open.
        if (noun_head(i + 1) && !L.noun_plural) modifier_ = true;
        return Upos::NOUN;
      }
      if (L.adj) return Upos::ADJ;
      if (L.verb) return Upos::VERB;
      return L.adv ? Upos::ADV : Upos::NOUN;
    }

    // Right after the subject, before any verb: "a person walks", "they walk", "a person jump hop".
    if (subject_ && !clause_verb_ && (pt == Upos::NOUN || pt == Upos::PRON || pt == Upos::ADV)) {
      const Lex* n = at(i + 1);
      if (L.adv && !L.verb_s && n && n->word && n->closed == Closed::None && n->verb &&
          (n->verb_s || n->verb_past || n->verb_ing))
        return Upos::ADV;  // "a man sideways jumps"
      if (L.verb_s && L.verb) return Upos::VERB;
      if (L.verb_base) {
        if (pt == Upos::PRON || pt == Upos::ADV || subject_plural_ || !L.noun) return Upos::VERB;
        return Upos::NOUN;
      }
    }

    // Coordination: "walks forward and turns", "his arms and legs", "then sits".
    if (pt == Upos::CCONJ || comma_ || prev_word() == "then" ||
        (pt == Upos::ADV && L.verb_s &&
         (ept == Upos::CCONJ || (before_adv >= 0 && lx_[before_adv].w == "then")))) {
      int left = prev_;
      while (left >= 0 && (out_[left].upos == Upos::CCONJ || lx_[left].w == "then")) --left;
      const Upos lt = left >= 0 ? out_[left].upos : Upos::X;
      if (lt == Upos::NOUN && L.noun && prev_word() != "then") {
        const bool left_plural = out_[left].lemma != out_[left].text;
        if ((left_plural == L.noun_plural && !(L.verb_s && L.fv > L.fn)) || !L.verb) return Upos::NOUN;
      }
      if (lt == Upos::ADJ && L.adj && !L.verb_s) return Upos::ADJ;
      if (lt == Upos::ADV && L.adv && (!L.verb_s || L.adv_lemma)) return Upos::ADV;
      // A bare comma is weaker evidence than "and"/"then": "jogging forwards, arms bent".
      const bool comma_only = comma_ && pt != Upos::CCONJ && prev_word() != "then";
      if (L.verb && (clause_verb_ || lt == Upos::VERB || prev_word() == "then" || prev_ < 0) &&
          !(comma_only && L.noun && L.fv < L.fn))
        return Upos::VERB;
    }

    // After a verb: adverbs ("walks forward slowly"), modifiers and objects.
    if (pt == Upos::VERB || (clause_verb_ && (pt == Upos::ADV || pt == Upos::ADP))) {
      if (L.adj && noun_head(i + 1) && !L.adv) { modifier_ = true; return Upos::ADJ; }
      if (L.adv && (!L.noun || L.fr >= L.fn)) return Upos::ADV;
      if (L.adj && noun_head(i + 1)) { modifier_ = true; return Upos::ADJ; }
      if (L.noun) return Upos::NOUN;
      if (L.adj) return Upos::ADJ;
      if (L.verb) return Upos::VERB;
      return Upos::ADV;
    }

    // After an indefinite pronoun an adjective follows it: "lifts something heavy".
    if (pt == Upos::PRON && L.adj &&
        (prev_word().rfind("some", 0) == 0 || prev_word().rfind("any", 0) == 0 ||
         prev_word().rfind("every", 0) == 0 || prev_word().rfind("no", 0) == 0))
      return Upos::ADJ;
    // After the object: "walks a circle counterclockwise", "kicks the leg forward".
    if (clause_verb_ && (pt == Upos::NOUN || pt == Upos::PRON) && L.adv && (!L.verb_s || L.adv_lemma) &&
        !noun_head(i + 1) && (!L.noun || L.fr > 0 || L.fn == 0))
      return Upos::ADV;

    if (pt == Upos::AUX) {
      if (L.adj) return Upos::ADJ;
      if (L.adv) return Upos::ADV;
      if (L.noun) return Upos::NOUN;
      if (L.verb) return Upos::VERB;
    }

    // Start of a sentence: a subject noun before its verb, else an imperative-like verb.
    if (prev_ < 0) {
      std::size_t j = i + 1;  // skip adverbs: "human slowly goes"
      while (at(j) && at(j)->word && at(j)->closed == Closed::None && at(j)->adv && !at(j)->verb &&
             !at(j)->noun)
        ++j;
      const Lex* nv = at(j);
      const bool verb_follows =
          nv && nv->word &&
          ((nv->closed == Closed::None && (nv->verb_s || nv->verb_ing || nv->verb_past)) ||
           nv->closed == Closed::Aux || nv->closed == Closed::Modal);
      if (L.noun && verb_follows) return Upos::NOUN;
      if (L.adj && noun_head(i + 1)) { modifier_ = true; return Upos::ADJ; }
      if (L.verb && (L.verb_base || L.verb_s)) return Upos::VERB;
    }
    return by_frequency(L);
  }

  std::string lemma_of(std::size_t i, Upos tag) const {
    const Lex& L = lx_[i];
    switch (tag) {
      case Upos::NOUN:
        // spaCy keeps singular nouns (NN) as they are and lemmatizes plurals (NNS).
        return L.noun_plural ? lex_.lemmatize(L.w, WordClass::Noun) : L.w;
      case Upos::VERB: {
        if (L.w == "left") return L.w;
        const bool base_context =
            (prev_tag() == Upos::PART && prev_word() == "to") ||
            (prev_tag() == Upos::AUX && is_modal_or_do(prev_word())) || subject_plural_;
        if (L.verb_base && (lex_.exceptions(L.w, WordClass::Verb).empty() || base_context) &&
            !L.verb_ing)
          return L.w;
        return lex_.lemmatize(L.w, WordClass::Verb);
      }
      case Upos::ADJ:
        return lex_.is_lemma(L.w, WordClass::Adj) ? L.w : lex_.lemmatize(L.w, WordClass::Adj);
      default:
        return L.w;
    }
  }

  // The word HumanML3D stores for a reading.
  static std::string output_word(const std::string& text, Upos tag, const std::string& lemma) {
    return (tag == Upos::NOUN || tag == Upos::VERB) && text != "left" ? lemma : text;
  }

  bool known(const std::string& word) const { return vocabulary_->count(word) > 0; }

  // See PosTagger's constructor: replace an out-of-vocabulary result by the first in-vocabulary
  // lemma candidate of the same tag, else of another reading the word has.
  void prefer_known(std::size_t i) {
    TaggedWord& t = out_[i];
    const Lex& L = lx_[i];
    if (known(output_word(t.text, t.upos, t.lemma))) return;
    auto candidates = [&](Upos tag) -> std::vector<std::string> {
      if (tag != Upos::NOUN && tag != Upos::VERB) return {L.w};
      const WordClass c = tag == Upos::NOUN ? WordClass::Noun : WordClass::Verb;
      std::vector<std::string> out = lex_.lemma_candidates(L.w, c);
      if (lex_.is_lemma(L.w, c)) out.insert(out.begin(), L.w);  // the base-form reading (NN, VB)
      return out;
    };
    std::vector<Upos> tags = {t.upos};
    const std::pair<bool, Upos> readings[] = {
        {L.verb, Upos::VERB}, {L.noun, Upos::NOUN}, {L.adj, Upos::ADJ}, {L.adv, Upos::ADV}};
    for (const auto& [can, tag] : readings)
      if (can && tag != t.upos) tags.push_back(tag);
    for (const Upos tag : tags)
      for (const auto& lemma : candidates(tag))
        if (known(output_word(L.w, tag, lemma))) {
          t.upos = tag;
          t.lemma = lemma;
          return;
        }
  }

  void advance(std::size_t i, Upos tag) {
    const bool in_np = np_ != Np::None;
    switch (tag) {
      case Upos::DET: case Upos::NUM: np_ = Np::Det; break;
      case Upos::ADP: np_ = np_start(i + 1) ? Np::Adp : Np::None; break;
      case Upos::ADJ: if (!modifier_) np_ = Np::None; else if (np_ == Np::None) np_ = Np::Det; break;
      case Upos::NOUN: case Upos::PRON:
        if (!modifier_) {
          np_ = Np::None;
          if (!clause_verb_) {
            subject_ = true;
            subject_plural_ = tag == Upos::PRON ? plural_pronoun(lx_[i].w)
                                                : out_[i].lemma != out_[i].text;
          }
        }
        break;
      case Upos::VERB:
        if (!(modifier_ && in_np)) { clause_verb_ = true; np_ = Np::None; }
        break;
      case Upos::AUX: clause_verb_ = true; np_ = Np::None; break;
      case Upos::PART:
        np_ = Np::None;
        break;
      default: np_ = Np::None; break;
    }
    prev_ = static_cast<int>(i);
    comma_ = false;
  }

  const WordNetLexicon& lex_;
  const std::unordered_set<std::string>* vocabulary_;
  std::vector<Lex> lx_;
  std::vector<TaggedWord> out_;
  int prev_ = -1;
  bool clause_verb_ = false, subject_ = false, subject_plural_ = false, comma_ = false;
  bool modifier_ = false;
  Np np_ = Np::None;
};

}  // namespace

const char* upos_name(Upos tag) {
  switch (tag) {
    case Upos::ADJ: return "ADJ";
    case Upos::ADP: return "ADP";
    case Upos::ADV: return "ADV";
    case Upos::AUX: return "AUX";
    case Upos::CCONJ: return "CCONJ";
    case Upos::DET: return "DET";
    case Upos::INTJ: return "INTJ";
    case Upos::NOUN: return "NOUN";
    case Upos::NUM: return "NUM";
    case Upos::PART: return "PART";
    case Upos::PRON: return "PRON";
    case Upos::PROPN: return "PROPN";
    case Upos::PUNCT: return "PUNCT";
    case Upos::SCONJ: return "SCONJ";
    case Upos::SYM: return "SYM";
    case Upos::VERB: return "VERB";
    case Upos::X: return "X";
  }
  return "X";
}

std::vector<TaggedWord> PosTagger::tag(const std::vector<std::string>& tokens) const {
  return Pass(tokens, *lex_, vocabulary_).run();
}

}  // namespace t2m::text
