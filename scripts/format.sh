#!/usr/bin/env bash
# Lays out every C++ file git tracks with clang-format and the repository's .clang-format.
#   scripts/format.sh           rewrite the files in place
#   scripts/format.sh --check   change nothing; list the files that differ and exit 1 (ctest clang_format)
# Exit 77 (ctest's skip) when clang-format is not installed (Debian: clang-format, scripts/debian-packages.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
check=0
if [[ "${1:-}" == "--check" ]]; then check=1; elif [[ $# -gt 0 ]]; then echo "usage: scripts/format.sh [--check]" >&2; exit 2; fi
if ! command -v clang-format >/dev/null; then
  echo "clang-format is not installed (apt-get install clang-format): the layout check is skipped" >&2
  exit 77
fi
mapfile -d '' files < <(git ls-files -z -- '*.cc' '*.h' '*.h.in' 2>/dev/null || true)
if ((${#files[@]} == 0)); then
  # Not a git checkout (e.g. an exported tree): every C++ file below src, tests and fuzz.
  mapfile -d '' files < <(find src tests fuzz \( -name '*.cc' -o -name '*.h' \) -print0)
fi
if ((check)); then
  bad=()
  for f in "${files[@]}"; do
    clang-format --style=file "$f" | cmp -s - "$f" || bad+=("$f")
  done
  if ((${#bad[@]})); then
    printf '%s\n' "${bad[@]}" | sed 's/^/not laid out as .clang-format says: /' >&2
    echo "${#bad[@]} of ${#files[@]} files differ from clang-format $(clang-format --version | grep -o '[0-9][0-9.]*' | head -1); run scripts/format.sh" >&2
    exit 1
  fi
  echo "${#files[@]} files follow .clang-format"
else
  clang-format -i --style=file "${files[@]}"
  echo "formatted ${#files[@]} files"
fi
