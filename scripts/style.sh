#!/usr/bin/env bash
# The habits that keep the code clean, as checks (ctest style.*):
#   scripts/style.sh format [--fix]   the C++ follows .clang-format (--fix rewrites it so)
#   scripts/style.sh tidy [BUILD]     src/ and cli/ are clean under .clang-tidy (BUILD holds
#                                     compile_commands.json; default build/)
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  format)
    # Not the benchmarks' virtual environments (bench/.venv*), which hold Python packages' own headers.
    mapfile -t files < <(find src cli tests bench -path 'bench/.venv*' -prune -o \( -name '*.h' -o -name '*.cpp' \) -print | sort)
    if [ "${2:-}" = --fix ]; then clang-format -i "${files[@]}"; exit; fi
    clang-format --dry-run --Werror "${files[@]}"
    echo "style: ${#files[@]} files follow .clang-format"
    ;;
  tidy)
    build=${2:-build}
    mapfile -t files < <(find src cli -name '*.cpp' | sort)
    log=$(mktemp)
    trap 'rm -f "$log"' EXIT
    printf '%s\n' "${files[@]}" | xargs -n1 -P2 clang-tidy -p "$build" --quiet > "$log" 2>/dev/null || true
    if grep -q "warning:\|error:" "$log"; then
      grep -A3 "warning:\|error:" "$log" >&2
      echo "style: clang-tidy found $(grep -c 'warning:\|error:' "$log") problem(s) in src/ and cli/" >&2
      exit 1
    fi
    echo "style: ${#files[@]} files clean under .clang-tidy"
    ;;
  *) echo "usage: scripts/style.sh format [--fix] | tidy [BUILD]" >&2; exit 2 ;;
esac
