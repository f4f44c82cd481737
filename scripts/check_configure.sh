#!/usr/bin/env bash
# Configures (without building) every combination of OAT's documented CMake options, so that
# an option combination that does not configure can never land unseen again (it once broke
# the README's main job). Two configurations run at a time; each takes about a second.
# Combinations that differ only in options without effect (the test selections without
# OAT_BUILD_TESTS) are configured once.
set -euo pipefail
cd "$(dirname "$0")/.."

# OAT_WERROR only adds compiler flags and cannot break a configuration: it is left ON.
options=(OAT_BUILD_TESTS OAT_BUILD_BENCHMARKS OAT_HEAVY_TESTS OAT_SANITIZE
         OAT_PRECOMPILED_HEADERS OAT_UNIT_TESTS)
gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

n=${#options[@]}
combos=$((1 << n))
configure_one() {
  local mask=$1 flags=(-DOAT_WERROR=ON) i
  for ((i = 0; i < n; ++i)); do
    if (((mask >> i) & 1)); then flags+=("-D${options[i]}=ON"); else flags+=("-D${options[i]}=OFF"); fi
  done
  if ! cmake -S . -B "$scratch/$mask" "${gen[@]}" "${flags[@]}" >"$scratch/$mask.log" 2>&1; then
    echo "check_configure: does not configure: ${flags[*]}" >&2
    grep -m 10 -i -A 3 "error" "$scratch/$mask.log" >&2 || tail -20 "$scratch/$mask.log" >&2
    return 1
  fi
  rm -rf "${scratch:?}/$mask"
}

failed=0
checked=0
pids=()
for ((mask = 0; mask < combos; ++mask)); do
  # Without OAT_BUILD_TESTS (bit 0) the two test selections (OAT_HEAVY_TESTS, bit 2, and
  # OAT_UNIT_TESTS, bit 5) do nothing, and without OAT_UNIT_TESTS neither does
  # OAT_HEAVY_TESTS: configure each such case once, with the idle options off.
  if (((mask & 1) == 0 && (mask & ((1 << 2) | (1 << 5))) != 0)); then continue; fi
  if (((mask & (1 << 5)) == 0 && (mask & (1 << 2)) != 0)); then continue; fi
  configure_one "$mask" &
  pids+=($!)
  checked=$((checked + 1))
  if ((${#pids[@]} >= 2)); then
    wait "${pids[0]}" || failed=$((failed + 1))
    pids=("${pids[@]:1}")
  fi
done
for pid in "${pids[@]}"; do wait "$pid" || failed=$((failed + 1)); done

if ((failed > 0)); then
  echo "check_configure: $failed of $checked option combinations failed to configure" >&2
  exit 1
fi
echo "check_configure: all $checked distinct combinations of ${options[*]} configure"
