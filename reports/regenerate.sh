#!/usr/bin/env bash
# Regenerates reports/<name>/ for every problem in problems/ (one command, from the repository
# root: `bash reports/regenerate.sh`). Batch problems get their summary under reports/<name>/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/codesign
for f in problems/*.toml; do
  name=$(basename "$f" .toml)
  rm -rf "reports/$name"
  if grep -q '^\[batch\]' "$f"; then
    "$bin" batch "$f" --out "reports/$name" --quiet
    rm -rf "reports/$name/jobs" "reports/$name/shards"
  else
    "$bin" run "$f" --out "reports/$name" --quiet > /dev/null
  fi
  echo "reports/$name"
done
