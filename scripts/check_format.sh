#!/usr/bin/env bash
# The format check (issue #21): every C++ file added or changed since this script was added must
# read exactly as clang-format writes it with the repository's .clang-format (Google style, 120
# columns). A ratchet: files nobody has touched since keep their layout until they are next changed,
# and whoever changes one formats it whole (--fix).
#   scripts/check_format.sh          # check; lists the files that differ and exits 1
#   scripts/check_format.sh --fix    # rewrite those files in place
set -euo pipefail
cd "$(dirname "$0")/.."
fix=0
[ "${1:-}" = "--fix" ] && fix=1
command -v clang-format >/dev/null || { echo "check_format: clang-format not found (scripts/setup.sh installs it)" >&2; exit 2; }
# the commit that added this script: the baseline
baseline=$(git log --diff-filter=A --format=%H -- scripts/check_format.sh 2>/dev/null | tail -1 || true)
if [ -z "$baseline" ] || ! git cat-file -e "${baseline}^{commit}" 2>/dev/null; then
  echo "check_format: the commit that added scripts/check_format.sh is not in this clone (shallow?): nothing checked"
  exit 0
fi
# changed since the baseline, committed or not; untracked new files too
mapfile -t files < <({ git diff --name-only --diff-filter=AMR "$baseline" -- '*.cpp' '*.hpp' '*.h';
                      git ls-files --others --exclude-standard -- '*.cpp' '*.hpp' '*.h'; } | sort -u)
bad=()
for f in "${files[@]}"; do
  [ -f "$f" ] || continue
  if ! clang-format --style=file "$f" | cmp -s - "$f"; then
    bad+=("$f")
    [ "$fix" = 1 ] && clang-format --style=file -i "$f"
  fi
done
if [ "${#bad[@]}" -eq 0 ]; then
  echo "check_format: ${#files[@]} file(s) changed since ${baseline:0:12}, all formatted"
  exit 0
fi
if [ "$fix" = 1 ]; then
  printf 'check_format: formatted %s\n' "${bad[@]}"
  exit 0
fi
printf 'check_format: not as clang-format writes it: %s\n' "${bad[@]}" >&2
echo "check_format: run scripts/check_format.sh --fix" >&2
exit 1
