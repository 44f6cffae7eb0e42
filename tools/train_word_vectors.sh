#!/usr/bin/env bash
# Trains 300-d word vectors for the T2M text encoders when the official GloVe matrix
# (glove/our_vab_data.npy) is not at hand:
#   1. the KIT-ML captions (annotations.json) are lemmatized by OUR tokenizer (t2m_tokenize --words
#      --vocab words.txt: ambiguous lemmas resolved towards T2M words),
#      so the corpus uses exactly the words the networks will look up ("kick", not "kicks");
#   2. Debian's fasttext trains a skipgram model on them (single thread + fixed seed: reproducible);
#      plus, when a dataset folder is given, its captions' stored tokens (texts/*.txt, already lemmatized
#      by the same tokenizer when `t2m dataset build` wrote them), so every word the dataset uses is covered;
#   3. the vectors of the words shared with the T2M vocabulary (words.txt), plus sos/eos/unk
#      (from fastText's character n-grams, since they never occur in text), are written in the
#      GloVe text format; a JSON file next to it records how they were made.
#
#   4. with ANCHORS_TXT: every word of WORDS_TXT gets a row (words outside the corpus from their
#      character n-grams), and the vectors are retrofitted to WordNet (t2m_retrofit, model/text/retrofit.h):
#      the words of ANCHORS_TXT (the training captions' words) stay exactly as they are, every other word
#      moves towards the words WordNet relates it to, so "stroll" reads near "walk" and "veer" near "turn".
#
# usage: tools/train_word_vectors.sh BUILD_DIR OUT_DIR [ANNOTATIONS_JSON] [WORDS_TXT] [DATASET_DIR] [ANCHORS_TXT]
#   BUILD_DIR  a build folder holding model/text/t2m_tokenize (and t2m_retrofit)
#   DATASET_DIR  a HumanML3D-layout folder (texts/) whose captions join the corpus ("" for none)
#   OUT_DIR    receives kit_fasttext_300d.txt (+ .json); intermediate files go to OUT_DIR/work/
# Needs: fasttext, jq (Debian packages of the same names).
set -euo pipefail

if [[ $# -lt 2 ]]; then
  sed -n '2,27p' "$0" >&2
  exit 2
fi
build_dir=$1
out_dir=$2
here=$(cd "$(dirname "$0")/.." && pwd)
annotations=${3:-$here/../shared/data/kit-ml/annotations.json}
words=${4:-$here/../shared/data/t2m-vocab/words.txt}
dataset=${5:-}
anchors=${6:-}
tokenize=$build_dir/model/text/t2m_tokenize
retrofit=$build_dir/model/text/t2m_retrofit

dim=300
epochs=20
window=5
min_count=1
seed=0
bucket=200000  # character n-gram buckets (fastText's 2M default makes a 2.4 GB model)

for tool in fasttext jq; do
  command -v "$tool" >/dev/null || { echo "error: '$tool' not found (apt-get install $tool)" >&2; exit 1; }
done
[[ -x $tokenize ]] || { echo "error: $tokenize not built (ninja -C $build_dir t2m_tokenize)" >&2; exit 1; }
[[ -f $annotations ]] || { echo "error: $annotations: no such file" >&2; exit 1; }
[[ -f $words ]] || { echo "error: $words: no such file" >&2; exit 1; }
if [[ -n $anchors ]]; then
  [[ -f $anchors ]] || { echo "error: $anchors: no such file" >&2; exit 1; }
  [[ -x $retrofit ]] || { echo "error: $retrofit not built (ninja -C $build_dir t2m_retrofit)" >&2; exit 1; }
fi

work=$out_dir/work
mkdir -p "$work"
start=$(date +%s)

# 1. captions -> lemmatized words, one caption per line.
jq -r '.[].annotations[].text | gsub("[\r\n]"; " ")' "$annotations" > "$work/kit_captions.txt"
"$tokenize" --words --vocab "$words" --keep-going < "$work/kit_captions.txt" 2> "$work/tokenize.log" | grep -v '^$' \
  > "$work/kit_corpus.txt" || true
[[ -s $work/kit_corpus.txt ]] || { echo "error: empty corpus (see $work/tokenize.log)" >&2; exit 1; }
if [[ -n $dataset ]]; then
  [[ -d $dataset/texts ]] || { echo "error: $dataset/texts: no such folder" >&2; exit 1; }
  # caption#word/POS word/POS ...#from#to -> the words of the stored tokens, one caption per line.
  find "$dataset/texts" -name '*.txt' -print0 | sort -z | xargs -0 cat | cut -d'#' -f2 \
    | sed -E 's#/[A-Z]+##g' | grep -v '^$' >> "$work/kit_corpus.txt"
fi

# 2. skipgram.
fasttext skipgram -input "$work/kit_corpus.txt" -output "$work/kit_skipgram" -dim $dim -epoch $epochs \
  -ws $window -minCount $min_count -bucket $bucket -thread 1 -seed $seed -verbose 0

# 3. GloVe text format over the shared vocabulary (+ sos/eos/unk), in words.txt order.
tr -s ' ' '\n' < "$work/kit_corpus.txt" | sort -u > "$work/corpus_words.txt"
if [[ -n $anchors ]]; then
  { printf 'sos\neos\nunk\n'; grep -vxE 'sos|eos|unk' "$words" | awk '!seen[$0]++' || true; } > "$work/selected_words.txt"
else
  { printf 'sos\neos\nunk\n'; grep -vxE 'sos|eos|unk' "$words" | grep -Fxf "$work/corpus_words.txt" || true; } \
    > "$work/selected_words.txt"
fi
tmp=$out_dir/.kit_fasttext_300d.txt.tmp
fasttext print-word-vectors "$work/kit_skipgram.bin" < "$work/selected_words.txt" | sed 's/ *$//' > "$tmp"
retrofitted=0
if [[ -n $anchors ]]; then
  { cat "$anchors"; printf 'sos\neos\nunk\n'; } > "$work/anchors.txt"
  "$retrofit" "$tmp" "$work/anchors.txt" "$work/retrofitted.txt" --corpus "$work/corpus_words.txt" | tee "$work/retrofit.log"
  retrofitted=$(sed -nE 's/^retrofitted ([0-9]+) of.*/\1/p' "$work/retrofit.log")
  mv "$work/retrofitted.txt" "$tmp"
fi
mv "$tmp" "$out_dir/kit_fasttext_300d.txt"
end=$(date +%s)

vocab=$(grep -c . "$words")
rows=$(grep -c . "$work/selected_words.txt")
shared=$(grep -vxE 'sos|eos|unk' "$work/selected_words.txt" | grep -cFxf "$work/corpus_words.txt" || true)
corpus_lines=$(grep -c . "$work/kit_corpus.txt")
corpus_tokens=$(wc -w < "$work/kit_corpus.txt")
corpus_vocab=$(grep -c . "$work/corpus_words.txt")
failed=$(grep -c . "$work/tokenize.log" || true)
jq -n --arg annotations "$annotations" --arg words "$words" --arg dataset "${dataset:-none}" --arg fasttext "$(dpkg-query -W -f='${Version}' fasttext 2>/dev/null || echo unknown)" \
  --argjson dim $dim --argjson epochs $epochs --argjson window $window --argjson min_count $min_count \
  --argjson seed $seed --argjson bucket $bucket --argjson corpus_lines "$corpus_lines" --argjson corpus_tokens "$corpus_tokens" \
  --argjson corpus_vocab "$corpus_vocab" --argjson vocab "$vocab" --argjson shared "$shared" --argjson rows "$rows" \
  --argjson seconds $((end - start)) --argjson tokenize_failures "${failed:-0}" \
  --arg anchors "${anchors:-none}" --argjson retrofitted "${retrofitted:-0}" \
  '{format: "GloVe text (word v1 ... v300)", method: "fasttext skipgram on KIT-ML captions lemmatized by t2m_tokenize --words --vocab words.txt, plus the dataset captions tokens",
    annotations: $annotations, dataset_captions: $dataset, t2m_vocabulary: $words, fasttext_version: $fasttext,
    params: {dim: $dim, epoch: $epochs, ws: $window, minCount: $min_count, bucket: $bucket, thread: 1, seed: $seed},
    corpus: {captions: $corpus_lines, tokens: $corpus_tokens, distinct_words: $corpus_vocab, tokenize_failures: $tokenize_failures},
    coverage: {t2m_words: $vocab, shared_with_corpus: $shared, rows_written: $rows,
               note: (if $anchors == "none" then "sos/eos/unk come from character n-grams; T2M words absent from KIT fall back to unk"
                      else "every T2M word has a row: words absent from the corpus from character n-grams, then retrofitted" end)},
    retrofit: (if $anchors == "none" then null else {method: "Faruqui et al. 2015 retrofitting to WordNet 3.0 (synonyms, hypernyms, similar, derivations; 3 senses), Jacobi, 10 iterations, alpha 1 (0 for words outside the corpus), anchored words unchanged (t2m_retrofit)",
              anchors: $anchors, rows_moved: $retrofitted} end),
    seconds: $seconds}' > "$out_dir/kit_fasttext_300d.json"
echo "wrote $out_dir/kit_fasttext_300d.txt: $rows rows ($shared of $vocab T2M words in the corpus), $((end - start)) s"
