#!/usr/bin/env bash
# The project's one test command, for a newcomer on a fresh Debian or Ubuntu
# machine and for CI (.ci/run calls exactly this). It installs what the tests
# need and is missing, saying what it installs, then checks formatting, runs
# clippy with warnings as errors, and runs the whole test suite.
#
#   ./check.sh
#
# Build outputs go to $CARGO_TARGET_DIR when it is set (CI keeps it outside the
# clone, so warm runs reuse it); tools to $SPGCRACK_TOOLS (default
# /var/tmp/spgcrack-tools).
set -euo pipefail
cd "$(dirname "$0")"
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"

say() { echo "check.sh: $*"; }

# Debian packages: Mesa's software Vulkan for the screenshot tests (no GPU or
# display needed), Xvfb to look at the window by hand, Chromium for the browser
# test (WebGL2 on SwiftShader), Open MPI and libclang (the `mpi` feature's
# bindings) for the MPI tests.
need=(mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri xvfb xauth libxkbcommon-x11-0 chromium libopenmpi-dev openmpi-bin libclang-dev)
if command -v dpkg-query >/dev/null; then
    missing=()
    for p in "${need[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    if ((${#missing[@]})); then
        sudo=""
        [ "$(id -u)" -eq 0 ] || sudo="sudo"
        say "installing Debian packages: ${missing[*]}"
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
    fi
else
    say "not a Debian system: install by hand what these name: ${need[*]}"
fi
# Mesa's WSI wants a runtime dir even when nothing is presented.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/spgcrack-xdg-$(id -u)}"
mkdir -p -m 700 "$XDG_RUNTIME_DIR"

# Rust components and the browser build's target.
for c in rustfmt clippy; do
    rustup component list --installed | grep -q "^$c" || { say "adding the $c component"; rustup component add "$c"; }
done
rustup target list --installed | grep -qx wasm32-unknown-unknown || {
    say "adding the wasm32-unknown-unknown target"
    rustup target add wasm32-unknown-unknown
}

# Rerun's own tools check the recordings (tests/tests/recording.rs): PyPI's
# rerun-sdk at exactly the rerun crate's version, in a venv in the tools folder.
export SPGCRACK_TOOLS="${SPGCRACK_TOOLS:-/var/tmp/spgcrack-tools}"
rerun_version=$(awk '/^name = "rerun"$/ {getline; gsub(/version = |"/, ""); print; exit}' Cargo.lock)
venv="$SPGCRACK_TOOLS/rerun-sdk-$rerun_version"
if [ ! -e "$venv/.installed" ]; then
    say "installing rerun-sdk $rerun_version into $venv (once, a few minutes)"
    mkdir -p "$SPGCRACK_TOOLS"
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet "rerun-sdk==$rerun_version"
    echo "$rerun_version" > "$venv/.installed"
fi
"$venv/bin/rerun" --version

# wasm-bindgen-cli at Cargo.lock's version (web/build.sh, which the browser test
# runs, would install it too).
bindgen_version=$(awk '/^name = "wasm-bindgen"$/ {getline; gsub(/version = |"/, ""); print; exit}' Cargo.lock)
bindgen="$SPGCRACK_TOOLS/wasm-bindgen-$bindgen_version/bin/wasm-bindgen"
if [ ! -x "$bindgen" ]; then
    say "installing wasm-bindgen-cli $bindgen_version into $SPGCRACK_TOOLS (once, a few minutes)"
    cargo install --quiet wasm-bindgen-cli --version "$bindgen_version" --root "$SPGCRACK_TOOLS/wasm-bindgen-$bindgen_version"
fi
"$bindgen" --version

cargo --version
rustc --version

say "cargo fmt --check"
cargo fmt --all --check
say "cargo clippy (warnings are errors)"
cargo clippy --release --workspace --all-targets -- -D warnings
# The tests turn on the app's `mpi` feature; the default build (no MPI) is the
# one users run, so it is checked on its own too.
say "cargo clippy of the default build, without the mpi feature"
cargo clippy --release -p spgcrack --all-targets -- -D warnings
say "cargo test"
cargo test --release --workspace
