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

# The app itself in a window, when a virtual display and a screen grabber are installed
# (apt-get install xvfb x11-apps imagemagick).
if command -v xvfb-run >/dev/null && command -v xwd >/dev/null && command -v convert >/dev/null; then
  export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
  chmod 700 "$XDG_RUNTIME_DIR"
  xvfb-run -a -s "-screen 0 1400x860x24" sh -c "
    TAPOM_VIEW_EXIT_AFTER=100000 '$bin' view scenes/window.toml 2>/dev/null &
    pid=\$!
    sleep 8
    xwd -root -silent | convert xwd:- screenshots/app-window.png
    kill \$pid"
  echo "captured the app window to screenshots/app-window.png"
else
  echo "skipped the app window screenshot (needs xvfb-run, xwd and convert)"
fi
