#!/usr/bin/env bash
# Python tests: builds and installs the package from ./python into its own venv
# (.venv-py/, made with python3 -m venv; numpy, pytest and maturin come from the
# registry, and for the notebook and pandas tests nbclient, ipykernel and pandas),
# then runs pytest on python/tests. Extra arguments go to pytest.
#
# Re-runs skip the install when nothing the extension is built from has changed
# (a hash of python/ and the library's sources is kept in the venv). The Rust CLI
# (target/release/dexspace) is built too: the tests compare against its output.
#
# Environment: PYTHON (default python3) makes the venv; DEXSPACE_PY_FORCE=1 reinstalls.
# `--prepare` only makes the venv with its test packages (scripts/test does it while
# cargo builds), building nothing; `--install` also builds and installs the package,
# running no test (scripts/test does it while the Rust tests run).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv-py"
python="${PYTHON:-python3}"
cd "$root"

if [ ! -x "$venv/bin/python" ]; then
    echo "python-tests: creating $venv" >&2
    "$python" -m venv "$venv"
fi
vpy="$venv/bin/python"

# Everything the wheel is built from: the binding crate, the library and its data.
fingerprint() {
    find python/Cargo.toml python/pyproject.toml python/src python/dexspace \
        Cargo.toml Cargo.lock crates/dexspace/Cargo.toml crates/dexspace/src crates/dexspace/assets crates/workspace-hack robots -type f \
        -not -name '*.pyc' -not -path '*/__pycache__/*' -not -name '*.so' -print0 |
        sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1
}
stamp="$venv/.dexspace-build"
want="$(fingerprint)"
have="$(cat "$stamp" 2>/dev/null || true)"

# The test venv's packages: nbclient and ipykernel run examples/quickstart.ipynb,
# pandas is DexterityMap.to_pandas's optional dependency.
test_packages=(numpy pytest nbclient ipykernel pandas)
if ! "$vpy" -c "import numpy, pytest, nbclient, ipykernel, pandas" 2>/dev/null; then
    echo "python-tests: installing ${test_packages[*]}" >&2
    "$vpy" -m pip install --quiet --disable-pip-version-check "${test_packages[@]}"
fi
if [ "${1:-}" = --prepare ]; then
    exit 0
fi
if [ "${DEXSPACE_PY_FORCE:-0}" = 1 ] || [ "$want" != "$have" ] || ! "$vpy" -c "import dexspace" 2>/dev/null; then
    echo "python-tests: building and installing ./python (maturin, release)" >&2
    started=$(date +%s)
    # --force-reinstall: the version does not change between builds; --no-deps: numpy is there.
    "$vpy" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps ./python
    echo "python-tests: installed in $(( $(date +%s) - started )) s" >&2
    echo "$want" > "$stamp"
fi

if [ "${1:-}" = --install ]; then
    exit 0
fi

# The CLI the tests compare against (a no-op when it is up to date).
# With scripts/test's build settings, so that the binary it built is reused.
cargo build --release --quiet --config "$root/scripts/test-build.toml" --bin dexspace
DEXSPACE_BIN="$root/target/release/dexspace" "$vpy" -m pytest -q "$root/python/tests" "$@"
