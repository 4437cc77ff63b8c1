#!/usr/bin/env bash
# Builds the browser version of spgcrack into web/pkg/ and says how to serve it.
#   web/build.sh            release build (what CI and users run)
#   WASM_OPT=1 web/build.sh also shrinks the module with wasm-opt -O2 (npm's
#                          binaryen, installed into the tools folder; about 20 %
#                          smaller, 1.5 CPU minutes; Debian's binaryen 108 makes a
#                          module that fails to load, so it is never used)
# Needs: the wasm32 target (added with rustup if missing), wasm-bindgen-cli at
# exactly Cargo.lock's wasm-bindgen version (installed into the tools folder,
# $SPGCRACK_TOOLS or /var/tmp/spgcrack-tools, on first use).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    rustup target add wasm32-unknown-unknown
fi

version=$(awk '/^name = "wasm-bindgen"$/ {getline; gsub(/version = |"/, ""); print; exit}' Cargo.lock)
tools="${SPGCRACK_TOOLS:-/var/tmp/spgcrack-tools}"
bindgen="$tools/wasm-bindgen-$version/bin/wasm-bindgen"
if [ ! -x "$bindgen" ] || [ "$("$bindgen" --version | awk '{print $2}')" != "$version" ]; then
    echo "installing wasm-bindgen-cli $version into $tools (once; several minutes)" >&2
    cargo install --quiet wasm-bindgen-cli --version "$version" --root "$tools/wasm-bindgen-$version"
fi

# A target folder of its own: the browser test runs this script while `cargo
# test` holds the lock on the main one.
target_dir="${CARGO_TARGET_DIR:-$root/target}/web"
# No debug line tables in the module (a third of its size).
CARGO_PROFILE_RELEASE_DEBUG=false \
    cargo build --release -p spgcrack --bin spgcrack --target wasm32-unknown-unknown --target-dir "$target_dir"
rm -rf web/pkg.tmp
"$bindgen" --target web --no-typescript --out-dir web/pkg.tmp --out-name spgcrack \
    "$target_dir/wasm32-unknown-unknown/release/spgcrack.wasm"
if [ "${WASM_OPT:-0}" = 1 ]; then
    opt="$tools/binaryen/node_modules/.bin/wasm-opt"
    if [ ! -x "$opt" ]; then
        mkdir -p "$tools/binaryen"
        npm install --silent --prefix "$tools/binaryen" binaryen
    fi
    "$opt" -O2 --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext --enable-mutable-globals \
        web/pkg.tmp/spgcrack_bg.wasm -o web/pkg.tmp/spgcrack_bg.opt.wasm
    mv web/pkg.tmp/spgcrack_bg.opt.wasm web/pkg.tmp/spgcrack_bg.wasm
fi
rm -rf web/pkg && mv web/pkg.tmp web/pkg
size=$(stat -c %s web/pkg/spgcrack_bg.wasm)
echo "built web/pkg/spgcrack_bg.wasm ($((size / 1024)) KiB)"
echo "serve it with:  python3 -m http.server 8080 --bind 127.0.0.1 --directory web   then open http://127.0.0.1:8080/"
