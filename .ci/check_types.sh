#!/usr/bin/env bash
# mypy over the modules the wheel ships: the wheel is unpacked into a temp dir and checked
# there (`mypy -p abc_env`), because the editable install maps agents/ and train/ into
# abc_env through an import finder that mypy cannot follow. Config: [tool.mypy] in
# pyproject.toml. Usage: .ci/check_types.sh [WHEEL]
set -euo pipefail
cd "$(dirname "$0")/.."
config="$(realpath pyproject.toml)"
wheel="$(realpath "${1:-$(.ci/build_wheel.sh | tail -1)}")"
tree="$(mktemp -d)"
trap 'rm -rf "$tree"' EXIT
python -m zipfile -e "$wheel" "$tree"
rm -rf "$tree"/abc_env-*.dist-info
cd "$tree"
MYPYPATH="$tree" python -m mypy --config-file "$config" --cache-dir "$tree/.mypy_cache" -p abc_env
