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
# Interreflection (issue 5), two bounces: mirrors (reflected bundles) and glossy and diffuse
# surfaces (gather bundles), beside the path tracer at the same max_bounces.
for name in mirror glossy; do
  scene=scenes/glossy/scene.xml
  [ "$name" = mirror ] && scene=scenes/examples/mirror.toml
  render "$scene" --max-bounces 2 -o "$out/${name}_bundle.png" -o "$tmp/${name}_bundle.exr" \
    --stats "$tmp/${name}_stats.json"
  render "$scene" --max-bounces 2 --integrator reference --spp "$spp" \
    -o "$out/${name}_oracle.png" -o "$tmp/${name}_oracle.exr"
  "$bt" compare "$tmp/${name}_bundle.exr" "$tmp/${name}_oracle.exr" \
    --mask-above 50 --scale 0.05 -o "$out/${name}_diff.png" > "$out/${name}_diff.txt"
done
# Lights of any shape (issue 14): Mitsuba's own Cornell box (a quad area emitter on a mesh) and
# point, spot and directional lights with hard shadows, direct light.
for name in mitsuba_cbox punctual; do
  scene=scenes/punctual/scene.xml
  [ "$name" = mitsuba_cbox ] && scene=scenes/mitsuba_cbox/cbox-rgb.xml
  render "$scene" --max-bounces 1 -o "$out/${name}_bundle.png" -o "$tmp/${name}_bundle.exr"
  render "$scene" --max-bounces 1 --integrator reference --spp "$spp" \
    -o "$out/${name}_oracle.png" -o "$tmp/${name}_oracle.exr"
  "$bt" compare "$tmp/${name}_bundle.exr" "$tmp/${name}_oracle.exr" \
    --mask-above 5 --scale 0.05 -o "$out/${name}_diff.png" > "$out/${name}_diff.txt"
done
# The bundle tree of a 1-pixel view of the mirror scene (needs Graphviz's dot).
if command -v dot >/dev/null; then
  "$bt" render scenes/examples/mirror.toml --width 1 --height 1 --max-bounces 2 -q \
    --quality 1,16,2,0,2,1 -o "$tmp/one.png" --bundle-graph "$tmp/tree.dot"
  dot -Tsvg "$tmp/tree.dot" -o "$out/mirror_bundle_tree.svg"
fi
render --aov albedo -o "$out/default_albedo.png" --aov normal -o "$out/default_normal.png" \
  --aov bundles -o "$out/default_bundles.png" --aov coverage -o "$out/default_coverage.png"
echo "wrote $out"
