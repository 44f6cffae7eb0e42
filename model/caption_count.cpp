// count_caption_words (model/caption_words.h): the training captions' words of a dataset split.
#include <fstream>
#include <sstream>
#include <string>

#include "model/caption_words.h"
#include "model/dataset/text_lines.h"
#include "skeleton/error.h"

namespace t2m::bundle {

CaptionWords count_caption_words(const std::filesystem::path& dataset, const std::string& split) {
  const std::filesystem::path list = dataset / (split + ".txt");
  std::ifstream in(list);
  if (!in) fail(list.string(), "", "missing or unreadable split list");
  CaptionWords out;
  out.split = split;
  std::string id;
  while (std::getline(in, id)) {
    while (!id.empty() && (id.back() == '\r' || id.back() == ' ')) id.pop_back();
    if (id.empty()) continue;
    const std::filesystem::path texts = dataset / "texts" / (id + ".txt");
    if (!std::filesystem::is_regular_file(texts)) fail(texts.string(), "", "missing (listed in " + list.string() + ")");
    for (const dataset::TextLine& line : dataset::read_text_file(texts)) {
      std::istringstream tokens(line.tokens);
      std::vector<std::string> t;
      for (std::string tok; tokens >> tok;) t.push_back(tok);
      out.add_caption(t);
    }
  }
  return out;
}

}  // namespace t2m::bundle
