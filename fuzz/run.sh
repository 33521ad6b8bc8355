#!/usr/bin/env bash
# Runs every fuzz target (or those named) for SECONDS each (default 600) with libFuzzer, on a
# nightly toolchain (`rustup toolchain install nightly`, `cargo install cargo-fuzz`). Each
# target's corpus lives in fuzz/corpus/TARGET (not committed) and is packed, minimised with
# `cargo fuzz cmin`, into fuzz/corpora/TARGET.tar.gz (committed) after each run; a fresh
# checkout unpacks it, or seeds an empty corpus from the repository's scenes. Each run's last
# status line is appended to fuzz/runs.log; fuzz/summary.py writes the table in
# docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")"
SECONDS_EACH="${SECONDS_EACH:-600}"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(scene_xml scene_toml scene_obj scene_ply scene_gltf image_input window_split bundle_render)
fi
seed() {
  local t=$1 dir=corpus/$1
  mkdir -p "$dir"
  [ -n "$(ls -A "$dir" 2>/dev/null)" ] && return
  if [ -f "corpora/$t.tar.gz" ]; then tar -xzf "corpora/$t.tar.gz" -C "$dir"; return; fi
  case $t in
    scene_xml) cp ../scenes/*/scene.xml "$dir"/ 2>/dev/null || true ;;
    scene_toml) cp ../scenes/examples/*.toml "$dir"/ ;;
    scene_obj) for f in ../scenes/box_in_box/meshes/*.obj; do (printf '\0'; cat "$f") > "$dir/$(basename "$f")"; done ;;
    scene_ply) printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' > "$dir/tri.ply" ;;
    *) ;;
  esac
}
for t in "${targets[@]}"; do
  seed "$t"
  log=$(mktemp)
  start=$(date -u +%FT%TZ)
  status=0
  cargo +nightly fuzz run -O "$t" "corpus/$t" -- -max_total_time="$SECONDS_EACH" -rss_limit_mb=4096 -max_len=65536 >"$log" 2>&1 || status=$?
  last=$(grep -E "^#[0-9]+" "$log" | tail -1 || true)
  crash=$(grep -E "SUMMARY|panicked at" "$log" | head -2 | tr '\n' ' ' || true)
  echo "$start $t ${SECONDS_EACH}s exit=$status | $last | $crash" >> runs.log
  if [ $status -ne 0 ]; then cp "$log" "crash-$t.log"; fi
  rm -f "$log"
  cargo +nightly fuzz cmin -O "$t" "corpus/$t" >/dev/null 2>&1 || true
  mkdir -p corpora
  tar -czf "corpora/$t.tar.gz" -C "corpus/$t" .
done
