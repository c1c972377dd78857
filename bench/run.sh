#!/usr/bin/env bash
# make bench: every benchmark, side by side with its peer, as Markdown on stdout.
set -euo pipefail
build=${1:-build}
here=$(dirname "$0")
echo "## I/O (bench/io.sh)"
bash "$here/io.sh" "$build"
