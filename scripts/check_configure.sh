#!/usr/bin/env bash
# Configures (without building) every combination of OAT's documented CMake options, so that
# an option combination that does not configure can never land unseen again (it once broke
# the README's main job). Combinations that differ only in options without effect (the test
# selections without OAT_BUILD_TESTS, OAT_PYTHON under OAT_SANITIZE) are configured once.
# One build tree serves them all: the first configure is a fresh one, and each further
# combination reconfigures it with every option given, which reruns all of OAT's CMake logic
# but not the compiler checks and package searches (0.3 s a combination instead of 3 s of
# CPU; docs/building.md).
set -euo pipefail
cd "$(dirname "$0")/.."

# OAT_WERROR only adds compiler flags and cannot break a configuration: it is left ON.
options=(OAT_BUILD_TESTS OAT_BUILD_BENCHMARKS OAT_HEAVY_TESTS OAT_SANITIZE
         OAT_PRECOMPILED_HEADERS OAT_UNIT_TESTS OAT_PYTHON)
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

n=${#options[@]}
combos=$((1 << n))
failed=0
checked=0
for ((mask = 0; mask < combos; ++mask)); do
  # Without OAT_BUILD_TESTS (bit 0) the two test selections (OAT_HEAVY_TESTS, bit 2, and
  # OAT_UNIT_TESTS, bit 5) do nothing, and without OAT_UNIT_TESTS neither does
  # OAT_HEAVY_TESTS; OAT_SANITIZE (bit 3) turns OAT_PYTHON (bit 6) off: configure each such
  # case once, with the idle options off.
  if (((mask & 1) == 0 && (mask & ((1 << 2) | (1 << 5))) != 0)); then continue; fi
  if (((mask & (1 << 5)) == 0 && (mask & (1 << 2)) != 0)); then continue; fi
  if (((mask & (1 << 3)) != 0 && (mask & (1 << 6)) != 0)); then continue; fi
  flags=(-DOAT_WERROR=ON)
  for ((i = 0; i < n; ++i)); do
    if (((mask >> i) & 1)); then flags+=("-D${options[i]}=ON"); else flags+=("-D${options[i]}=OFF"); fi
  done
  checked=$((checked + 1))
  gen=("${generator[@]}")
  [ -e "$scratch/tree/CMakeCache.txt" ] && gen=()  # a reconfigure keeps the tree's generator
  if ! cmake -S . -B "$scratch/tree" "${gen[@]}" "${flags[@]}" >"$scratch/log" 2>&1; then
    echo "check_configure: does not configure: ${flags[*]}" >&2
    grep -m 10 -i -A 3 "error" "$scratch/log" >&2 || tail -20 "$scratch/log" >&2
    failed=$((failed + 1))
    # A failed configure can leave the tree half-written: the next one starts afresh.
    rm -rf "${scratch:?}/tree"
  fi
done

if ((failed > 0)); then
  echo "check_configure: $failed of $checked option combinations failed to configure" >&2
  exit 1
fi
echo "check_configure: all $checked distinct combinations of ${options[*]} configure"
