#!/usr/bin/env bash
# Proves the install list complete: every file the configured build takes from the system, and every
# command and data file the demo and the tests use, must come from a Debian package that is in the list
# or pulled in by one of its packages (their Depends and Pre-Depends, recursively, without Recommends, as
# `apt-get install --no-install-recommends` installs them), or from the base every Debian system has
# (Essential and Priority: required). A development machine that has more installed can no longer hide
# a missing package: the check names it. Run by the tests (ctest: deps.*).
#
#   scripts/check-deps.sh [--packages FILE] [--build DIR]
#
# Exit 0 when complete; 1 naming each missing package and the files that need it; 2 on bad usage.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
list="$root/scripts/debian-packages.txt"
build="$root/build"
while [ $# -gt 0 ]; do
  case "$1" in
    --packages) list=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "check-deps: unknown argument $1 (usage: check-deps.sh [--packages FILE] [--build DIR])" >&2; exit 2 ;;
  esac
done
[ -r "$list" ] || { echo "check-deps: $list: cannot read the install list" >&2; exit 2; }
[ -r "$build/system-files.txt" ] || { echo "check-deps: $build/system-files.txt: configure the build first (scripts/build.sh)" >&2; exit 2; }

# Commands the demo, the test command and the end-to-end tests run (scripts/, tests/e2e/), and the data
# they read. The build's own tools come from system-files.txt.
commands=(bash realpath ctest timeout seq awk dd chown chmod su hostname pgrep pkill
          munged slurmctld slurmd sinfo sbatch parallel vulkaninfo clang-format clang-tidy find xargs
          clang-14 clang++-14 wc sed teem-unu plastimatch)
data=(/usr/share/mricron/templates/ch2.nii.gz                       # the demo's volume
      /usr/share/vulkan/icd.d/lvp_icd.x86_64.json                   # lavapipe, the device on every machine
      /usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json    # the GPU tests run under it
      /usr/lib/llvm-14/lib/clang/14.0.6/lib/linux/libclang_rt.fuzzer-x86_64.a   # scripts/fuzz.sh links it
      /usr/bin/python3 /usr/lib/python3/dist-packages/nibabel/__init__.py        # tests/e2e/test_nibabel.cpp
      /usr/lib/python3/dist-packages/pydicom/__init__.py                         # tests/e2e/test_dicom.cpp
      /usr/lib/python3.11/venv/__init__.py /usr/lib/x86_64-linux-gnu/libOSMesa.so.8)  # bench.compare_vtk.quick

mapfile -t listed < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' -e '/^$/d' "$list")
[ ${#listed[@]} -gt 0 ] || { echo "check-deps: $list names no package" >&2; exit 2; }

# --- What the list installs: its packages and their dependency closure --------------------------------
# In an "a | b" group apt installs the first alternative it can; a virtual package, one of its providers
# (all of them are counted: apt-cache cannot tell which one apt would pick).
direct_dependencies() {
  apt-cache depends --no-recommends --no-suggests --no-conflicts --no-breaks --no-replaces --no-enhances "$@" 2>/dev/null |
    awk '
      /^[^ ]/ { continuing = 0; next }
      /^ [ |](Pre)?Depends: / {
        or_next = substr($0, 2, 1) == "|"
        if (!continuing) satisfied = 0
        name = $2
        virtual = 0
        if (!satisfied) {
          if (name ~ /^</) virtual = 1
          else { print name; satisfied = 1 }
        }
        continuing = or_next
        next
      }
      /^    [^ ]/ { if (virtual) { print $1; satisfied = 1 } }
    ' | sed 's/:.*//' | sort -u
}

declare -A installs=() known=()
known_packages() { apt-cache show --no-all-versions "${listed[@]}" 2>/dev/null | awk '/^Package: / { print $2 }'; }
mapfile -t found < <(known_packages)
if [ ${#found[@]} -eq 0 ] && [ "$(id -u)" -eq 0 ]; then
  # A machine that had everything installed may never have fetched the package lists apt-cache reads.
  apt-get update -qq >/dev/null 2>&1 || true
  mapfile -t found < <(known_packages)
fi
for name in "${found[@]}"; do known[$name]=1; done
for p in "${listed[@]}"; do
  if [ -z "${known[$p]:-}" ]; then
    echo "check-deps: $list: no Debian package is called \"$p\" (run apt-get update if the list is old)" >&2
    exit 1
  fi
  installs[$p]=1
done
frontier=("${listed[@]}")
while [ ${#frontier[@]} -gt 0 ]; do
  next=()
  while read -r dep; do
    [ -n "$dep" ] && [ -z "${installs[$dep]:-}" ] && { installs[$dep]=1; next+=("$dep"); }
  done < <(direct_dependencies "${frontier[@]}")
  frontier=("${next[@]}")
done
# The base of every Debian 12 system (what debootstrap's minbase installs).
while read -r name essential priority; do
  if [ "$essential" = yes ] || [ "$priority" = required ]; then installs[$name]=1; fi
done < <(dpkg-query -W -f='${Package} ${Essential} ${Priority}\n')

# --- What the build and the tests use from the system ------------------------------------------------
declare -A why=()     # path -> what uses it
add() { [ -z "${why[$1]:-}" ] && why[$1]=$2 || true; }
while read -r f; do
  if [ -n "$f" ] && [ -e "$f" ]; then add "$f" "the build (CMake)"; fi   # absent ones CMake did not need
done < "$build/system-files.txt"
if [ -f "$build/build.ninja" ] && command -v ninja >/dev/null; then
  while read -r f; do add "$f" "the build (an included header)"; done < <(
    ninja -C "$build" -t deps 2>/dev/null | awk '/^    \// { print $1 }' | grep -v -e "^$root/" -e "^$build/" | sort -u)
fi
# The shared libraries the built programs load.
while read -r f; do add "$f" "the built programs (ldd)"; done < <(
  find "$build" -maxdepth 2 -type f -executable -name 'volcast*' -exec ldd {} + 2>/dev/null |
    awk '$2 == "=>" && $3 ~ /^\// { print $3 } $1 ~ /^\// && $1 !~ /:$/ { print $1 }' |
    grep -v -e "^$root/" -e "^$build/" | sort -u)
missing_here=()
for c in "${commands[@]}"; do
  if path=$(command -v "$c" 2>/dev/null) && [ "${path#/}" != "$path" ]; then
    add "$path" "the scripts and tests (command $c)"
  elif ! type -t "$c" >/dev/null 2>&1; then
    missing_here+=("command $c")
  fi
done
for f in "${data[@]}"; do
  if [ -e "$f" ]; then add "$f" "the demo and tests"; else missing_here+=("$f"); fi
done

# --- Which package each comes from --------------------------------------------------------------------
# dpkg knows a file by the path its package ships; on a merged-/usr system the same file is also reached
# through /bin, /lib, /sbin (or the other way round), and through symlinks.
declare -A owners=()
record_owners() {
  while IFS= read -r line; do
    case "$line" in diversion*) continue ;; esac
    local pkgs=${line%%: /*} path=/${line#*: /}
    owners[$path]="${pkgs//, / }"
  done < <(dpkg-query -S "$@" 2>/dev/null || true)
}
paths=("${!why[@]}")
record_owners "${paths[@]}"
declare -A alias_of=()
retry=()
for p in "${paths[@]}"; do
  [ -n "${owners[$p]:-}" ] && continue
  for alt in "$(readlink -f "$p")" "${p#/usr}" "/usr$p"; do
    if [ "$alt" != "$p" ] && [ -z "${alias_of[$alt]:-}" ]; then alias_of[$alt]=$p; retry+=("$alt"); fi
  done
done
[ ${#retry[@]} -gt 0 ] && record_owners "${retry[@]}"
for alt in "${!alias_of[@]}"; do
  p=${alias_of[$alt]}
  if [ -z "${owners[$p]:-}" ] && [ -n "${owners[$alt]:-}" ]; then owners[$p]=${owners[$alt]}; fi
done

# --- The verdict -------------------------------------------------------------------------------------
declare -A needed=()   # missing package -> the first file that needs it
unowned=()
for p in "${paths[@]}"; do
  if [ -z "${owners[$p]:-}" ]; then unowned+=("$p (used by ${why[$p]})"); continue; fi
  ok=""
  for pkg in ${owners[$p]}; do
    pkg=${pkg%%:*}
    [ -n "${installs[$pkg]:-}" ] && { ok=1; break; }
  done
  if [ -z "$ok" ]; then
    for pkg in ${owners[$p]}; do
      pkg=${pkg%%:*}
      [ -z "${needed[$pkg]:-}" ] && needed[$pkg]="$p (used by ${why[$p]})"
    done
  fi
done

status=0
for pkg in "${!needed[@]}"; do
  echo "check-deps: package $pkg is missing from $list: it provides ${needed[$pkg]}, and no listed package pulls it in" >&2
  status=1
done
for u in "${unowned[@]}"; do
  echo "check-deps: $u comes from no Debian package: a fresh machine will not have it" >&2
  status=1
done
for m in "${missing_here[@]}"; do
  echo "check-deps: $m is not on this machine, though the demo or the tests use it" >&2
  status=1
done
if [ $status -eq 0 ]; then
  echo "check-deps: complete: ${#paths[@]} system files and commands, all from the ${#listed[@]} packages of $(basename "$list"), their dependencies (${#installs[@]} packages with the base) or the base"
fi
exit $status
