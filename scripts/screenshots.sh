#!/usr/bin/env bash
# Renders the README's screenshots (screenshots/shots.txt) with `tapom render`, offscreen.
# Without a GPU this runs on Mesa's software Vulkan (apt-get install mesa-vulkan-drivers).
# Usage: scripts/screenshots.sh [path/to/tapom]   (default: builds it with cargo)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-}
if [ -z "$bin" ]; then
  cargo build --release --no-default-features --features viewer
  bin=${CARGO_TARGET_DIR:-target}/release/tapom
fi
grep -v '^\s*#' screenshots/shots.txt | while read -r file scene args; do
  [ -n "$file" ] || continue
  # shellcheck disable=SC2086
  "$bin" render "$scene" --out "screenshots/$file" $args
done
