#!/usr/bin/env bash
# Rebuilds assets/three/three-viewer.min.js, the minified three.js subset that
# `dexspace view` embeds in its HTML (crates/dexspace/src/view/ includes it with include_str!),
# and copies three.js's licence next to it. Needs node + npm; building dexspace
# itself does not (the bundle is committed).
#
# Versions are pinned in assets/three/package.json (three 0.187.0, esbuild 0.28.2).
set -euo pipefail

DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")/../assets/three" && pwd)"
cd "$DIR"
# `npm ci` installs exactly the versions of package-lock.json when there is one.
if [ -f package-lock.json ]; then
    npm ci --no-audit --no-fund
else
    npm install --no-audit --no-fund
fi
VERSION="$(node -p "JSON.parse(require('fs').readFileSync('node_modules/three/package.json')).version")"
npx esbuild entry.js --bundle --minify --format=iife --global-name=THREE \
    --target=es2020 --legal-comments=none \
    --banner:js="/* three.js $VERSION (subset: entry.js), MIT licence: assets/three/LICENSE */" \
    --outfile=three-viewer.min.js
# The bundle is inlined in a <script> element: it must not close it early.
if grep -qi '</script' three-viewer.min.js; then
    echo "build-three: the bundle contains </script; cannot inline it" >&2
    exit 1
fi
cp node_modules/three/LICENSE LICENSE
echo "build-three: $(wc -c < three-viewer.min.js) bytes, three $VERSION"
