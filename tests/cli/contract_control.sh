# Sourced by cli_contract.sh: vnmpc control.
expect 0 "control runs" -- "$vnmpc" -q control --y0 0,0,0,0 --t-end 0.032 --no-png --out "$tmp/ctl"
head -1 "$tmp/ctl/closed_loop.csv" | grep -q "^t,y1,y2,y3,y4,tau,proved," && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control closed_loop.csv header"; }
grep -q '"steps": 2' "$tmp/ctl/summary.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control summary.json steps"; }
grep -q '"periods_overrun": [0-9]' "$tmp/ctl/summary.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control summary.json periods_overrun"; }
# A plant whose dynamics are far faster than the period (mug = -1e30): an answer in a second, not
# a run of hours (dopri5 had no step limit).
sed 's/"mug": \[[^]]*\]/"mug": [-1e30, -1e30]/' "$src/data/scenario_a.truth.json" >"$tmp/fast_plant.json"
expect 1 "control a plant far faster than the period" -- timeout 60 "$vnmpc" -q control --plant-params "$tmp/fast_plant.json" --y0 0,0,0,0 --t-end 0.032 --no-png --out "$tmp/ctl_fast"
grep -q "the plant's simulation took more than\|the plant's state is no longer finite" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: fast plant message: $(cat "$tmp/err")"; }
expect 2 "control bad y0" -- "$vnmpc" control --y0 0,0,x,0 --out "$tmp/ctl_bad"
expect_one_line "control bad y0"
[ ! -e "$tmp/ctl_bad" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control bad input wrote output"; }
expect 2 "control missing params file" -- "$vnmpc" control --params "$tmp/none.json" --y0 0,0,0,0 --out "$tmp/ctl_bad"
grep -q "none.json:1:1:" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control params error names file:line:col"; }
expect 2 "control bad guide" -- "$vnmpc" control --y0 0,0,0,0 --guide best --out "$tmp/ctl_bad"
expect_one_line "control bad guide"
expect 2 "control bad threads" -- "$vnmpc" control --y0 0,0,0,0 --threads 3 --out "$tmp/ctl_bad"
expect_one_line "control bad threads"
# The input's limit: a torque, or a voltage through the DC motor at every admissible arm speed
# (the QUBE's motor at 10 V: kt (10 - km 52.4) / rm = 0.038996 N*m); every applied input within it.
expect 0 "control --voltage-limit" -- "$vnmpc" -q control --y0 0,0,0,0 --t-end 0.16 --no-png --voltage-limit 10 --out "$tmp/ctl_volts"
python3 - "$tmp/ctl_volts" <<'PY' && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control --voltage-limit: limits or inputs"; }
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
lo, hi = s["input_limits"][0]
exact = 0.042 * (10 - 0.042 * 52.4) / 8.4
assert -hi == lo and exact - 1e-12 < hi <= exact, (lo, hi)
assert abs(s["tolerance"] - 2 * hi / 64) < 1e-15, s["tolerance"]
taus = [float(r["tau"]) for r in csv.DictReader(open(d + "/closed_loop.csv"))]
assert taus and all(lo <= t <= hi for t in taus), taus
PY
expect 0 "control --input-limit" -- "$vnmpc" -q control --y0 0,0,0,0 --t-end 0.032 --no-png --input-limit 0.5 --tol 0.1 --out "$tmp/ctl_tau"
grep -q '"tolerance": 0.1' "$tmp/ctl_tau/summary.json" && grep -A1 '"input_limits"' "$tmp/ctl_tau/summary.json" | grep -q '\[' && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control --input-limit summary"; }
for bad in "--voltage-limit 2" "--input-limit 1e308" "--input-limit 0.5 --voltage-limit 10" "--voltage-limit 10 --motor 0.042,-1,8.4" "--voltage-limit 10 --motor 1,2" "--input-limit -1" "--input-limit nan"; do
  # shellcheck disable=SC2086
  expect 2 "control $bad refused" -- "$vnmpc" control --y0 0,0,0,0 --t-end 0.032 $bad --out "$tmp/ctl_bad"
  expect_one_line "control $bad refused"
  [ ! -e "$tmp/ctl_bad" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control $bad wrote output"; }
done
# The voltage as the input (--actuator voltage): the DC motor in the model, +-10 V by default.
expect 0 "control --actuator voltage" -- "$vnmpc" -q control --y0 0,0,0,0 --t-end 0.032 --no-png --actuator voltage --out "$tmp/ctl_v"
head -1 "$tmp/ctl_v/closed_loop.csv" | grep -q "^t,y1,y2,y3,y4,voltage,proved," && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control --actuator voltage closed_loop.csv header: $(head -1 "$tmp/ctl_v/closed_loop.csv")"; }
python3 -c "import json,sys; s=json.load(open(sys.argv[1])); assert s['input_limits'] == [[-10.0, 10.0]] and s['tolerance'] == 20 / 64, s" "$tmp/ctl_v/summary.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control --actuator voltage limits"; }
for bad in "--actuator current" "--actuator voltage --input-limit 0.01" "--actuator voltage --motor 0,0.042,8.4"; do
  # shellcheck disable=SC2086
  expect 2 "control $bad refused" -- "$vnmpc" control --y0 0,0,0,0 --t-end 0.032 $bad --out "$tmp/ctl_bad"
  expect_one_line "control $bad refused"
  [ ! -e "$tmp/ctl_bad" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control $bad wrote output"; }
done
