// t2m_tokenize: reads one caption per line on stdin and writes its HumanML3D tokens on stdout,
// one line per input line.
//   t2m_tokenize [--words] [--vocab FILE] [--keep-going] [--wordnet DIR]
//   --words       write only the words ("a man kick"), e.g. for training word vectors
//   --vocab FILE  resolve ambiguous lemmas/readings towards the words of FILE (one per line,
//                 e.g. the T2M words.txt), see CaptionTokenizerConfig::vocabulary
//   --keep-going  a caption that cannot be tokenized gives an empty line (reported on stderr)
//                 instead of stopping with exit code 1
#include <fstream>
#include <iostream>
#include <string>

#include "model/text/caption_tokenizer.h"
#include "skeleton/error.h"

int main(int argc, char** argv) {
  bool words_only = false, keep_going = false;
  t2m::text::CaptionTokenizerConfig config;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--words") {
      words_only = true;
    } else if (arg == "--keep-going") {
      keep_going = true;
    } else if (arg == "--wordnet" && i + 1 < argc) {
      config.wordnet.dir = argv[++i];
    } else if (arg == "--vocab" && i + 1 < argc) {
      std::ifstream in(argv[++i]);
      if (!in) {
        std::cerr << "t2m_tokenize: " << argv[i] << ": cannot open the vocabulary file\n";
        return 1;
      }
      for (std::string word; in >> word;) config.vocabulary.push_back(word);
    } else {
      std::cerr << "usage: t2m_tokenize [--words] [--vocab FILE] [--keep-going] [--wordnet DIR] < captions\n";
      return 2;
    }
  }
  try {
    const t2m::text::CaptionTokenizer tokenizer(config);
    std::string line;
    std::size_t line_no = 0, failed = 0;
    while (std::getline(std::cin, line)) {
      ++line_no;
      try {
        const auto tokens = tokenizer.tokenize(line, "stdin:" + std::to_string(line_no));
        std::string out;
        for (const auto& t : tokens) {
          if (!out.empty()) out += ' ';
          out += words_only ? t.word : t.token();
        }
        std::cout << out << '\n';
      } catch (const t2m::Error& e) {
        std::cerr << "t2m_tokenize: " << e.what() << '\n';
        if (!keep_going) return 1;
        ++failed;
        std::cout << '\n';
      }
    }
    if (failed) std::cerr << "t2m_tokenize: " << failed << " of " << line_no << " lines gave no tokens\n";
  } catch (const t2m::Error& e) {
    std::cerr << "t2m_tokenize: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
