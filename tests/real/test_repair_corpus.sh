#!/usr/bin/env bash
# tests/real/test_repair_corpus.sh SVAM SRCDIR [CORPUS] — every broken mesh of the corpus
# (tests/data/real/PROVENANCE: its "known defects" field is not "none") repairs with
# `svam check --repair all` into a file that a second, independent `svam check` (no
# repair) passes as a valid solid. Skips (77) when the corpus was not extracted.
# CORPUS: the build-corpus directory of scripts/corpus.sh ($SVAM_CORPUS_DIR/.. or
# SRCDIR/build-corpus by default).
set -u
svam="$1"; src="$2"
corpus="${3:-${SVAM_CORPUS_DIR:+$SVAM_CORPUS_DIR/..}}"; corpus="${corpus:-$src/build-corpus}"
prov="$src/tests/data/real/PROVENANCE"
[ -f "$corpus/READY" ] || { echo "corpus not extracted ($corpus): run scripts/corpus.sh"; exit 77; }
tmp="${SVAM_TEST_TMP:-/tmp}/repair-corpus"
rm -rf "$tmp"; mkdir -p "$tmp"
n=0; bad=0
while IFS='|' read -r id pkg _ path _ _ _ _ defects; do
  id=$(echo "$id" | tr -d ' '); pkg=$(echo "$pkg" | tr -d ' '); path=$(echo "$path" | tr -d ' ')
  case "$id" in ''|'#'*) continue ;; esac
  case "$defects" in *"none (valid solid)"*) continue ;; esac
  file="$corpus/extracted/$pkg/${path#./}"
  n=$((n + 1))
  if ! "$svam" check --repair all -o "$tmp/$id.stl" "$file" >"$tmp/$id.log" 2>&1; then
    echo "FAIL $id: svam check --repair all exit $?: $(tail -1 "$tmp/$id.log")"; bad=$((bad + 1)); continue
  fi
  if ! "$svam" check "$tmp/$id.stl" >"$tmp/$id.check" 2>&1; then
    echo "FAIL $id: the repaired mesh is not a valid solid: $(tail -1 "$tmp/$id.check")"; bad=$((bad + 1)); continue
  fi
  echo "ok   $id ($(echo "$defects" | cut -c1-70))"
done <"$prov"
echo "$n broken meshes, $bad not repaired"
[ "$n" -ge 10 ] && [ "$bad" = 0 ]
