#!/usr/bin/env bash
# Build abc_env's wheel from a clean export of the committed tree (git archive HEAD: no
# egg-info, no caches, no untracked files) into DIR (default .ci/out/dist); print its path.
set -euo pipefail
cd "$(dirname "$0")/.."
out="$(realpath -m "${1:-.ci/out/dist}")"
src="$(mktemp -d)"
trap 'rm -rf "$src"' EXIT
git archive --format=tar HEAD | tar -x -C "$src"
rm -rf "$out" && mkdir -p "$out"
python -m build --wheel --outdir "$out" "$src" >"$out/build.log" 2>&1 \
    || { cat "$out/build.log"; exit 1; }
ls "$out"/abc_env-*.whl
