#!/usr/bin/env bash
# Makes the bundled default model (assets/default) from nothing but ../shared/data, exactly as it was
# made (assets_spec/default_model.md): two Bandai-Namco datasets (the generator's with widened
# captions, the evaluator's with the plain ones), word vectors over every T2M word retrofitted to
# WordNet with the training captions' words anchored, the snippet autoencoder and the evaluator on
# the plain captions, `t2m train all --resume` (length estimator and generator) with
# assets_spec/train_budget_6h.json and then assets_spec/train_budget_6h_rare_phase.json, `t2m eval`
# recorded into the bundle, the sentence checks, and the copy into assets/default with its provenance.
#
# usage: tools/train_default_model.sh BUILD_DIR WORK_DIR [STEP...]
#   BUILD_DIR  a Release build folder (app/t2m, model/text/t2m_tokenize, model/text/t2m_retrofit)
#   WORK_DIR   receives dataset/, dataset-eval/, wv/, train/, eval.json, sentences.md, everyday.md, times.txt
#   STEP       any of dataset vectors train eval package sentences (default: all, in that order);
#              a step whose output exists is not redone (delete it to redo it). `train` may be
#              stopped at any point and run again: it resumes exactly (checkpoints every 500 steps
#              and at each epoch's end).
# Needs: fasttext, jq, wordnet-base (scripts/setup.sh installs them). About 7.5 h on 2 cores idle, most of it the generator.
set -euo pipefail

if [[ $# -lt 2 ]]; then
  sed -n '2,18p' "$0" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "$1" && pwd)
mkdir -p "$2"
work=$(cd "$2" && pwd)
shift 2
steps=("$@")
[[ ${#steps[@]} -gt 0 ]] || steps=(dataset vectors train eval package sentences)
shared=${T2M_SHARED_DIR:-$here/../shared}
t2m=$build/app/t2m
[[ -x $t2m ]] || { echo "error: $t2m not built" >&2; exit 1; }
for tool in jq fasttext; do
  command -v "$tool" >/dev/null || { echo "error: '$tool' not found (apt-get install $tool)" >&2; exit 1; }
done
export OMP_WAIT_POLICY=PASSIVE  # idle OpenMP threads sleep instead of spinning on the 2 cores
threads=2
seed=2022
config=$here/assets_spec/train_budget_6h.json
reps=${T2M_EVAL_REPS:-20}  # replications of the test-split evaluation (the paper: 20)

timed() {  # NAME COMMAND...: runs it, appends its wall time to times.txt
  local name=$1 start end
  shift
  start=$(date +%s)
  "$@"
  end=$(date +%s)
  echo "$name $((end - start)) s" | tee -a "$work/times.txt"
}

for step in "${steps[@]}"; do
  case $step in
  dataset)
    # The generator's and length estimator's dataset: one plain caption per styled clip and the
    # widened phrasing (assets_spec/default_model.md); the evaluator's and t2m eval's: the plain one.
    [[ -f $work/dataset/Mean.npy ]] ||
      timed dataset "$t2m" dataset build --source "$shared/data/bandai-namco" --out "$work/dataset" --seed $seed \
        --threads $threads --plain-captions 1 --varied-captions --quiet
    [[ -f $work/dataset-eval/Mean.npy ]] ||
      timed dataset-eval "$t2m" dataset build --source "$shared/data/bandai-namco" --out "$work/dataset-eval" \
        --seed $seed --threads $threads --quiet
    ;;
  vectors)
    if [[ ! -f $work/wv/kit_fasttext_300d.txt ]]; then
      # The bundle's vocabulary: the official T2M words plus the dataset's caption words outside them
      # (style words such as "youthful", "masculine", "nimbly"), which would otherwise all read as "unk".
      # Most frequent first (the order of their rows in the vectors).
      find "$work/dataset/texts" -name '*.txt' -print0 | sort -z | xargs -0 cat | cut -d'#' -f2 | tr ' ' '\n' \
        | sed -E 's#/[A-Z]+$##' | grep -v '^$' | sort | uniq -c | sort -rn | awk '{print $2}' \
        | grep -vxFf "$shared/data/t2m-vocab/words.txt" > "$work/extra_words.txt" || true
      cat "$shared/data/t2m-vocab/words.txt" "$work/extra_words.txt" > "$work/words_ext.txt"
      # The anchors of the retrofit: every word of the training captions keeps its vector.
      while read -r id; do cat "$work/dataset/texts/$id.txt"; done < "$work/dataset/train.txt" | cut -d'#' -f2 \
        | tr ' ' '\n' | sed -E 's#/[A-Z]+$##' | grep -v '^$' | LC_ALL=C sort -u > "$work/train_words.txt"
      timed vectors "$here/tools/train_word_vectors.sh" "$build" "$work/wv" "$shared/data/kit-ml/annotations.json" \
        "$work/words_ext.txt" "$work/dataset" "$work/train_words.txt"
    fi
    ;;
  train)
    # The autoencoder and the evaluator read the plain captions; `train all --resume` then skips
    # them (finished) and trains the length estimator and the generator on the widened ones.
    common=(--out train --config "$config" --vectors wv/kit_fasttext_300d.txt --seed $seed --threads $threads)
    # Two phases of the generator: the curriculum and 120 bucketed epochs (train_budget_6h.json),
    # then 140 more that favour the rare actions (the diagonal walks, walk-back: bucket_balance 0.8,
    # up to 8 repeats; train_budget_6h_rare_phase.json), resumed exactly from the first phase's end.
    rare=(--out train --config "$here/assets_spec/train_budget_6h_rare_phase.json" --vectors wv/kit_fasttext_300d.txt
          --seed $seed --threads $threads)
    [[ -f $work/phase2.done ]] || (
      cd "$work"
      [[ -f autoencoder.done ]] ||
        { timed autoencoder "$t2m" train autoencoder --data dataset-eval "${common[@]}" && touch autoencoder.done; }
      [[ -f evaluator.done ]] ||
        { timed evaluator "$t2m" train evaluator --data dataset-eval "${common[@]}" && touch evaluator.done; }
      [[ -f phase1.done ]] || { timed train "$t2m" train all --resume --data dataset "${common[@]}" && touch phase1.done; }
      timed train-rare-phase "$t2m" train all --resume --data dataset "${rare[@]}" && touch phase2.done)
    ;;
  eval)
    [[ -f $work/eval.json ]] ||
      timed eval "$t2m" eval --data "$work/dataset-eval" --bundle "$work/train/bundle" --replications "$reps" \
        --threads $threads --seed 0 --markdown --record --json "$work/eval.json" | tee "$work/eval.md"
    ;;
  package)
    # Provenance that holds on any machine (no absolute paths), then an atomic swap into assets/default.
    dest=$here/assets/default
    tmp=$here/assets/.default.tmp.$$
    rm -rf "$tmp"
    cp -r "$work/train/bundle" "$tmp"
    # The training captions' words (t2m train writes them; a bundle trained before did not).
    [[ -f $tmp/caption_words.json ]] || "$t2m" bundle caption-words "$tmp" --data "$work/dataset" --split train
    rev=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
    jq --arg rev "$rev" --arg seed "$seed" --arg reps "$reps" --rawfile times "$work/times.txt" '
      .provenance.data = "Bandai-Namco Research Motion Dataset 1 and 2 (2,775 takes, CC BY-NC 4.0) made into the HumanML3D layout by t2m dataset build --seed 2022: 4,782 motions with mirrors, 19,142 captions; the length estimator and generator read them with one plain caption per styled clip and widened phrasing (--plain-captions 1 --varied-captions), the autoencoder, the evaluator and t2m eval the plain captions; trained on train.txt, validated on val.txt, measured on test.txt" |
      .provenance.commands = [
        "t2m dataset build --source ../shared/data/bandai-namco --out dataset --seed 2022 --threads 2 --plain-captions 1 --varied-captions",
        "t2m dataset build --source ../shared/data/bandai-namco --out dataset-eval --seed 2022 --threads 2",
        "tools/train_word_vectors.sh build wv ../shared/data/kit-ml/annotations.json words_ext.txt dataset train_words.txt  # words_ext.txt = T2M words.txt + the 35 caption words outside it; train_words.txt = the 277 words of the train captions (anchored)",
        "t2m train autoencoder --data dataset-eval --out train --config assets_spec/train_budget_6h.json --vectors wv/kit_fasttext_300d.txt --seed 2022 --threads 2",
        "t2m train evaluator --data dataset-eval --out train --config assets_spec/train_budget_6h.json --vectors wv/kit_fasttext_300d.txt --seed 2022 --threads 2",
        "t2m train all --resume --data dataset --out train --config assets_spec/train_budget_6h.json --vectors wv/kit_fasttext_300d.txt --seed 2022 --threads 2  # in sittings, each resumed exactly",
        "t2m train all --resume --data dataset --out train --config assets_spec/train_budget_6h_rare_phase.json --vectors wv/kit_fasttext_300d.txt --seed 2022 --threads 2  # 140 more bucketed epochs favouring the rare actions",
        ("t2m eval --data dataset-eval --bundle train/bundle --replications " + $reps + " --threads 2 --seed 0 --record")] |
      .provenance.times = ($times | split("\n") | map(select(length > 0))) |
      .provenance.code_version = ("t2m-studio git " + $rev) |
      .provenance.license = "CC BY-NC 4.0: trained on the Bandai-Namco Research Motion Dataset; non-commercial use only, credit Bandai Namco Research Inc." |
      .provenance.recipe = "tools/train_default_model.sh; assets_spec/default_model.md"' \
      "$tmp/bundle.json" > "$tmp/bundle.json.new"
    mv "$tmp/bundle.json.new" "$tmp/bundle.json"
    "$t2m" bundle check "$tmp" >/dev/null
    rm -rf "$dest.old"
    [[ ! -e $dest ]] || mv "$dest" "$dest.old"
    mv "$tmp" "$dest"
    rm -rf "$dest.old"
    echo "packaged $dest"
    ;;
  sentences)
    "$here/tools/check_sentences.sh" "$here/assets/default" 8 | tee "$work/sentences.md"
    "$here/tools/check_everyday.sh" "$here/assets/default" 8 --dataset "$work/dataset" | tee "$work/everyday.md"
    ;;
  *)
    echo "error: unknown step '$step' (dataset vectors train eval package sentences)" >&2
    exit 2
    ;;
  esac
done
