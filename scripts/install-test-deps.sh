#!/usr/bin/env bash
# Installs what the browser and HDF5 tests need, only when it is missing:
#   - chromium: Debian's `chromium` (headless rendering of the viewer,
#     tests/external/view.rs); installing it needs root;
#   - h5py: a Python venv `.venv-test` with h5py (reading exported HDF5 files,
#     tests/external/reuleaux.rs); needs python3 with venv (root installs python3-venv).
#     With $DEXSPACE_TEST_PYTHON set (the test's override) that Python is checked instead;
#   - venv: a python3 ($PYTHON) that makes venvs (for h5py and scripts/python-tests.sh);
#   - xacro: in the same `.venv-test`, ROS's xacro through xacrodoc (the independent xacro
#     expander) and rtb-data (vendors' xacro description packages), pinned, for the
#     xacro oracle tests (tests/model/urdf_vendor.rs). With $DEXSPACE_TEST_PYTHON set
#     that Python is checked instead;
#   - mcap: in the same `.venv-test`, Foxglove's `mcap` reader and `mcap-ros2-support`
#     (a CDR decoder driven by the embedded ros2msg schemas), pinned, for the MCAP
#     export test (tests/external/mcap.rs). With $DEXSPACE_TEST_PYTHON set that Python
#     is checked instead;
#   - eaik: in the same `.venv-test`, EAIK (an analytic IK solver, pinned) for
#     scripts/compare-ik.py's test (tests/external/eaik_compare.rs);
#   - coal: in the same `.venv-test`, coal (the successor of FCL), pinned, the
#     independent shape distances of tests/external/collision_oracle.rs.
#   With $DEXSPACE_TEST_PYTHON set, the venv parts are checked in that Python instead.
#
#   scripts/install-test-deps.sh [chromium] [h5py] [venv] [xacro] [mcap] [eaik] [coal]    # no argument: all seven
#
# Exit 2 with one line naming the part and how to get it when a part cannot be had.
# Idempotent: a second run changes nothing and needs no network.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv-test"

fail() { echo "install-test-deps: $*" >&2; exit 2; }

# Chromium as tests/external/view.rs finds it: $DEXSPACE_CHROMIUM, /usr/bin/chromium, the PATH.
find_chromium() {
    local c
    for c in "${DEXSPACE_CHROMIUM:-}" /usr/bin/chromium "$(command -v chromium || true)"; do
        if [ -n "$c" ] && [ -f "$c" ] && [ -x "$c" ]; then
            echo "$c"
            return 0
        fi
    done
    return 1
}

# apt-get install PACKAGE, refreshing the package lists only when they are absent (a
# fresh image) or apt cannot find the package.
apt_install() {
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-cache show "$1" >/dev/null 2>&1; then
        apt-get update || fail "apt-get update failed (no network?)"
    fi
    apt-get install -y --no-install-recommends "$1" || fail "apt-get install $1 failed"
}

part_chromium() {
    local c
    if ! c="$(find_chromium)"; then
        if [ "$(id -u)" -ne 0 ]; then
            fail "chromium is missing and this is not root: run this script as root, or apt-get install chromium"
        fi
        apt_install chromium
        c="$(find_chromium)" || fail "chromium is still missing after apt-get install chromium"
    fi
    echo "install-test-deps: chromium: $("$c" --version 2>/dev/null || echo "$c")"
}

part_venv() {
    local python="${PYTHON:-python3}"
    command -v "$python" >/dev/null || fail "$python is missing: apt-get install python3 python3-venv"
    # Debian's python3 makes venvs only with python3-venv (ensurepip) installed.
    if ! "$python" -c 'import venv, ensurepip' >/dev/null 2>&1; then
        if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null; then
            fail "$python cannot make a venv: run this script as root, or apt-get install python3-venv"
        fi
        apt_install python3-venv
    fi
    echo "install-test-deps: venv: $("$python" --version 2>&1) makes venvs"
}

part_h5py() {
    # The test's own override: checked, never made.
    if [ -n "${DEXSPACE_TEST_PYTHON:-}" ]; then
        "$DEXSPACE_TEST_PYTHON" -c 'import h5py, numpy' >/dev/null 2>&1 \
            || fail "DEXSPACE_TEST_PYTHON=$DEXSPACE_TEST_PYTHON cannot import h5py and numpy"
        echo "install-test-deps: h5py in $DEXSPACE_TEST_PYTHON"
        return 0
    fi
    if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import h5py, numpy' >/dev/null 2>&1; then
        local python="${PYTHON:-python3}"
        part_venv
        "$python" -m venv "$VENV" || fail "$python -m venv $VENV failed"
        "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check h5py \
            || fail "pip install h5py into $VENV failed (no network?)"
    fi
    echo "install-test-deps: h5py $("$VENV/bin/python" -c 'import h5py; print(h5py.__version__)') in $VENV"
}

# Pinned: the oracle's output and the vendor files the tests expand must not drift.
XACRO_PACKAGES=(xacrodoc==2.0.1 xacro==2.2.0 rtb-data==2.0.0)
XACRO_IMPORT='import xacrodoc, xacro, rtbdata'

part_xacro() {
    venv_packages "xacro oracle" "$XACRO_IMPORT" \
        'print("xacrodoc", m.version("xacrodoc"), "xacro", m.version("xacro"), "rtb-data", m.version("rtb-data"))' \
        "${XACRO_PACKAGES[@]}"
}

# Pinned: an independent reader of the files `export --format mcap` writes.
MCAP_PACKAGES=(mcap==1.6.0 mcap-ros2-support==0.6.0)
MCAP_IMPORT='import mcap.reader, mcap_ros2.decoder'

# venv_packages WHAT IMPORT VERSIONS PACKAGE...: PACKAGE... pip-installed into .venv-test
# unless IMPORT already works there (or, with $DEXSPACE_TEST_PYTHON set, only checked in
# that Python); VERSIONS is Python code printing the installed versions.
venv_packages() {
    local what="$1" import="$2" versions="$3"
    shift 3
    if [ -n "${DEXSPACE_TEST_PYTHON:-}" ]; then
        "$DEXSPACE_TEST_PYTHON" -c "$import" >/dev/null 2>&1 \
            || fail "DEXSPACE_TEST_PYTHON=$DEXSPACE_TEST_PYTHON cannot run \`$import\` ($what)"
        echo "install-test-deps: $what in $DEXSPACE_TEST_PYTHON"
        return 0
    fi
    if [ ! -x "$VENV/bin/python" ]; then
        local python="${PYTHON:-python3}"
        part_venv
        "$python" -m venv "$VENV" || fail "$python -m venv $VENV failed"
    fi
    if ! "$VENV/bin/python" -c "$import" >/dev/null 2>&1; then
        "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "$@" \
            || fail "pip install $* into $VENV failed (no network?)"
    fi
    echo "install-test-deps: $what: $("$VENV/bin/python" -c "import importlib.metadata as m; $versions") in $VENV"
}

part_mcap() {
    venv_packages "mcap reader" "$MCAP_IMPORT" \
        'print("mcap", m.version("mcap"), "mcap-ros2-support", m.version("mcap-ros2-support"))' "${MCAP_PACKAGES[@]}"
}

# Pinned: an independent analytic IK solver (C++ with Python bindings) for
# scripts/compare-ik.py and its test (tests/external/eaik_compare.rs).
EAIK_PACKAGES=(EAIK==1.2.2)
EAIK_IMPORT='import eaik.IK_HP, numpy'

part_eaik() {
    venv_packages "EAIK" "$EAIK_IMPORT" 'print("EAIK", m.version("EAIK"), "numpy", m.version("numpy"))' "${EAIK_PACKAGES[@]}"
}

# Pinned: independent shape distances for the collision oracle test.
COAL_PACKAGES=(coal==3.0.3)
COAL_IMPORT='import coal, numpy'

part_coal() {
    venv_packages "coal" "$COAL_IMPORT" 'print("coal", m.version("coal"))' "${COAL_PACKAGES[@]}"
}

parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(chromium h5py venv xacro mcap eaik coal)
for part in "${parts[@]}"; do
    case "$part" in
        chromium | h5py | venv | xacro | mcap | eaik | coal) "part_$part" ;;
        *) fail "unknown part \`$part\` (chromium, h5py, venv, xacro, mcap, eaik, coal)" ;;
    esac
done
