#!/usr/bin/env bash
# Renders the pictures in docs/ (docs/images/*.png) with the current build, so that they stay
# true: the bundle integrator beside the reference path tracer and their difference, and the
# AOVs. Usage: docs/make_gallery.sh [SIZE] [SPP]   (defaults 256 and 1024)
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-256}
spp=${2:-1024}
cargo build --release -q
bt=target/release/bundletrace
out=docs/images
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
render() { "$bt" render "$@" --width "$size" -q; }

for name in default cornell pillars; do
  scene=()
  [ "$name" != default ] && scene=("scenes/$name/scene.xml")
  render "${scene[@]}" \
    --aov lit -o "$out/${name}_lit.png" --aov shadow -o "$out/${name}_shadow.png" \
    -o "$out/${name}_bundle.png" -o "$tmp/${name}_bundle.exr"
  if [ "$name" != pillars ]; then
    render "${scene[@]}" --integrator reference --spp "$spp" \
      -o "$out/${name}_oracle.png" -o "$tmp/${name}_oracle.exr"
    # |bundle − oracle|, white at 0.05; lights seen directly (and 2 px around) masked grey.
    "$bt" compare "$tmp/${name}_bundle.exr" "$tmp/${name}_oracle.exr" \
      --mask-above 50 --scale 0.05 -o "$out/${name}_diff.png" > "$out/${name}_diff.txt"
  fi
done
# Mirrors (reflected bundles); the path tracer's image would include diffuse interreflection,
# which the bundle integrator does not compute yet, so there is no difference image.
"$bt" render scenes/examples/mirror.toml --width "$size" -q -o "$out/mirror_bundle.png" 2>/dev/null
render --aov albedo -o "$out/default_albedo.png" --aov normal -o "$out/default_normal.png" \
  --aov bundles -o "$out/default_bundles.png" --aov coverage -o "$out/default_coverage.png"
echo "wrote $out"
