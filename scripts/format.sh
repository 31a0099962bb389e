#!/usr/bin/env bash
# The project's C++ layout (.clang-format, clang-format 14 as Debian 12 ships it).
#   scripts/format.sh           reformat every C++ file of the tree in place (tracked, and new files
#                               not yet added that .gitignore does not exclude)
#   scripts/format.sh --check   list the files that differ and exit 1 (CI: .ci/run)
set -euo pipefail
cd "$(dirname "$0")/.."
CF=${CLANG_FORMAT:-clang-format-14}
if ! command -v "$CF" >/dev/null; then
  echo "format.sh: $CF not found (apt-get install clang-format-14, or scripts/deps.sh --test)" >&2
  exit 2
fi
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files --cached --others --exclude-standard '*.cpp' '*.hpp' '*.h' '*.cc' | sort -u)
else  # a copy without .git: the source folders
  mapfile -t files < <(find lib formats tool tests \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.cc' \) | sort)
fi
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! "$CF" --style=file "$f" | cmp -s - "$f"; then
      echo "format.sh: $f is not formatted (run scripts/format.sh)" >&2
      bad=1
    fi
  done
  [ "$bad" = 0 ] && echo "format.sh: ${#files[@]} files formatted"
  exit "$bad"
fi
"$CF" --style=file -i "${files[@]}"
