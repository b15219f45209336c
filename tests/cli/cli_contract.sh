#!/usr/bin/env bash
# The vnmpc command-line contract (SPEC §7): exit statuses, one-line errors, atomic outputs.
# Usage: cli_contract.sh VNMPC SOURCE_DIR
set -u
vnmpc="$1"
src="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
passed=0
failed=0

# expect STATUS DESCRIPTION -- COMMAND...: runs COMMAND, checks its exit status, keeps its stderr.
expect() {
  local want="$1" what="$2"
  shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [ "$got" -eq "$want" ]; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
    echo "FAIL: $what: exit $got, expected $want"
    sed 's/^/    /' "$tmp/err" | head -5
  fi
}

# expect_one_line: the last command's standard error is exactly one line.
expect_one_line() {
  local lines
  lines=$(wc -l <"$tmp/err")
  if [ "$lines" -eq 1 ]; then passed=$((passed + 1)); else
    failed=$((failed + 1)); echo "FAIL: $1: $lines lines on stderr, expected 1"; fi
}

expect 0 "--help" -- "$vnmpc" --help
grep -q "demo" "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: --help lists demo"; }
expect 0 "--version" -- "$vnmpc" --version
grep -q "^vnmpc [0-9]" "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: --version prints vnmpc N"; }
expect 0 "demo --help" -- "$vnmpc" demo --help
expect 2 "no command" -- "$vnmpc"
expect_one_line "no command"
expect 2 "unknown command" -- "$vnmpc" frobnicate
expect_one_line "unknown command"
expect 2 "unknown flag" -- "$vnmpc" demo --no-such-flag
expect_one_line "unknown flag"
expect 2 "missing flag value" -- "$vnmpc" demo --out
expect_one_line "missing flag value"
# Every floating-point option refuses nan and inf, and an option whose default is a sentinel
# ("from the sidecar", "off", "automatic") a value given below it, naming the option; before,
# these ran with the default and exit 0 (generate --fs -1: a library message, exit 1).
[ -f "$src/data/scenario_a.csv" ] && cp "$src/data/scenario_a.csv" "$src/data/scenario_a.meta.json" "$tmp/"
for case in "--cutoff|nan|filter $tmp/scenario_a.csv --out $tmp/bad.csv" \
            "--encoder-cpr|-1|filter $tmp/scenario_a.csv --out $tmp/bad.csv" \
            "--encoder-cpr|2|filter $tmp/scenario_a.csv --out $tmp/bad.csv" \
            "--encoder-cpr|0.5|coverage --params paper $tmp/scenario_a.csv" \
            "--encoder-cpr|3|control --params paper --y0 0,0,0,0 --t-end 0.05 --out $tmp/bad" \
            "--plant-seed|-1|control --params paper --y0 0,0,0,0 --t-end 0.05 --out $tmp/bad" \
            "--kt|-1|filter $tmp/scenario_a.csv --out $tmp/bad.csv" \
            "--encoder-cpr|nan|identify $tmp/scenario_a.csv --out $tmp/bad" \
            "--control-step|-1|simulate --y0 0,0,0,0 --tau 0 --t-end 0.02 --out $tmp/bad.csv" \
            "--times|inf|simulate --y0 0,0,0,0 --tau 0 --t-end 0.02 --out $tmp/bad.csv" \
            "--time-budget|-1|control --params paper --y0 0,0,0,0 --t-end 0.05 --out $tmp/bad" \
            "--horizon|1e999|coverage --params paper $tmp/scenario_a.csv" \
            "--fs|-1|generate --scenario a --out $tmp/bad.csv" \
            "--fs|1e300|generate --scenario a --out $tmp/bad.csv"; do
  IFS='|' read -r opt val rest <<<"$case"
  # shellcheck disable=SC2086
  expect 2 "$opt $val refused" -- "$vnmpc" -q $rest "$opt" "$val"
  expect_one_line "$opt $val refused"
  grep -q -- "$opt: expected" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: $opt $val: the option named: $(cat "$tmp/err")"; }
  [ ! -e "$tmp/bad.csv" ] && [ ! -e "$tmp/bad" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: $opt $val wrote output"; }
done
# A subnormal number is finite: it passes the check (std::stod would have called it out of range).
expect 0 "a subnormal option value is a number" -- "$vnmpc" -q simulate --y0 0,0,0,0 --tau 0 --t-end 0.02 --rel-tol 1e-320 --out "$tmp/subnormal.csv"
# The same in a list of numbers (--model-error a,b); one beyond double's range is refused.
expect 0 "a subnormal number in a list is a number" -- "$vnmpc" -q coverage --params paper "$tmp/scenario_a.csv" --model-error 1e-320,0 --max-pieces 1
expect 2 "an overflowing number in a list" -- "$vnmpc" coverage --params paper "$tmp/scenario_a.csv" --model-error 1e400 --max-pieces 1
expect_one_line "an overflowing number in a list"
grep -q -- "--model-error: expected a finite number, got '1e400'" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: overflowing list number message: $(cat "$tmp/err")"; }

expect 0 "demo runs" -- "$vnmpc" --quiet demo --out "$tmp/demo" ${VNMPC_CONTRACT_QUICK:+--quick}
[ -s "$tmp/demo/report.md" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: demo wrote report.md"; }
ls -a "$tmp/demo" | grep -q '\.tmp' && { failed=$((failed + 1)); echo "FAIL: demo left a temporary file"; } || passed=$((passed + 1))

# Further per-command checks live next to the commands' own tests.
for extra in "$src"/tests/cli/contract_*.sh; do
  [ -f "$extra" ] || continue
  # shellcheck source=/dev/null
  source "$extra"
done

echo "cli contract: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
