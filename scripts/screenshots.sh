#!/usr/bin/env bash
# Renders the README's screenshots (screenshots/shots.txt) with `tapom render`, offscreen.
# Without a GPU this runs on Mesa's software Vulkan (apt-get install mesa-vulkan-drivers).
# Usage: scripts/screenshots.sh [path/to/tapom]   (default: builds it with cargo)
# The Panda shots need example-robot-data (pip install example-robot-data==6.0.0) and
# ROS_PACKAGE_PATH=<its site-packages>/cmeel.prefix/share, as .ci/run sets them.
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

# The app itself in a window under a virtual display (apt-get install xvfb): the app writes
# its own last frame (TAPOM_VIEW_SCREENSHOT), the same command tests/viewer.rs compares with.
if command -v xvfb-run >/dev/null; then
  export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
  chmod 700 "$XDG_RUNTIME_DIR"
  xvfb-run -a -s "-screen 0 1400x900x24" env TAPOM_VIEW_EXIT_AFTER=30 \
    TAPOM_VIEW_SCREENSHOT=screenshots/app-window.png "$bin" view scenes/window.toml
  echo "captured the app window to screenshots/app-window.png"
  # and with a mesh robot as it looks (example-robot-data's Panda, through ROS_PACKAGE_PATH)
  xvfb-run -a -s "-screen 0 1400x900x24" env TAPOM_VIEW_EXIT_AFTER=30 \
    TAPOM_VIEW_SCREENSHOT=screenshots/app-panda.png "$bin" view scenes/robots/panda_window.toml
  echo "captured the app window to screenshots/app-panda.png"
else
  echo "skipped the app window screenshot (needs xvfb-run)"
fi
