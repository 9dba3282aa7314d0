#!/usr/bin/env bash
# Refresh the vendored three.js in src/multibody/viz/static/ from the npm package `three` (MIT).
#
#   scripts/vendor_threejs.sh            # the pinned versions below
#   scripts/vendor_threejs.sh 0.188.0    # another three version (then update the pin here)
#
# npm installs `three` (and the bundler `esbuild`) in a temporary directory and
# bundles the parts of three the viewer uses with its OrbitControls into ONE minified
# classic script,
# static/three-bundle.min.js, that defines the global `THREE` (OrbitControls
# included). The viewer page inlines it in a <script>: nothing is imported, so
# it runs from file://, in an iframe srcdoc and under any host page's policy
# that allows inline scripts. Only that file, three's LICENSE and a version
# note are written to the repository; no node_modules ever appears in it.
set -euo pipefail
THREE_VERSION="${1:-0.187.0}"
ESBUILD_VERSION="0.28.2"
repo="$(cd "$(dirname "$0")/.." && pwd)"
dest="$repo/src/multibody/viz/static"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

cd "$tmp"
npm init -y >/dev/null
npm install --silent --no-audit --no-fund "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION"
# Only what viewer.js uses (and the tests read through multibodyViewer.THREE), so that
# esbuild drops the rest of three (all of it is ~770 KB). A class used in viewer.js but
# missing here is caught by tests/viz/test_viz_browser.py::test_page_defines_what_the_viewer_uses.
cat > entry.js <<'JS'
export {
  // renderer, scene, camera, lights
  WebGLRenderer, Scene, Color, PerspectiveCamera, OrthographicCamera, HemisphereLight,
  DirectionalLight, PointLight,
  // objects and materials
  Group, Mesh, MeshStandardMaterial, Line, LineBasicMaterial, ArrowHelper, GridHelper,
  DoubleSide, FrontSide,
  SRGBColorSpace,
  // geometry: one per multibody.viz.shapes geometry, and the Tube's curve
  BufferGeometry, BufferAttribute, BoxGeometry, CylinderGeometry, ConeGeometry, SphereGeometry,
  CircleGeometry, PlaneGeometry, TetrahedronGeometry, OctahedronGeometry,
  IcosahedronGeometry, TorusGeometry, TorusKnotGeometry, TubeGeometry, CatmullRomCurve3,
  // maths
  Vector2, Vector3, Matrix4,
} from 'three';
export { OrbitControls } from 'three/addons/controls/OrbitControls.js';
JS
npx --no-install esbuild entry.js --bundle --format=iife --global-name=THREE --minify \
    --legal-comments=inline \
    --target=es2020 --outfile=three-bundle.min.js --log-level=warning

mkdir -p "$dest"
if grep -qi -e '</script' -e '<!--' three-bundle.min.js; then
    echo "three-bundle.min.js contains '</script' or '<!--': it cannot be inlined" >&2
    exit 1
fi
cp three-bundle.min.js "$dest/three-bundle.min.js"
cp node_modules/three/LICENSE "$dest/LICENSE"
cat > "$dest/THREE_VERSION" <<TXT
three@$THREE_VERSION (https://www.npmjs.com/package/three, MIT: see LICENSE)
bundled with its examples/jsm/controls/OrbitControls.js into three-bundle.min.js
by scripts/vendor_threejs.sh using esbuild@$ESBUILD_VERSION
TXT
echo "vendored three@$THREE_VERSION into $dest:"
ls -l "$dest"
