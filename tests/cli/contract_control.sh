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
expect 2 "control bad fallback" -- "$vnmpc" control --y0 0,0,0,0 --fallback previous --out "$tmp/ctl_bad"
expect_one_line "control bad fallback"
# --fallback tail: a step without a proof sends the last proof's interval for its period while that
# proof's horizon lasts, so the period stays covered (a box of 5 % of the paper's widths from
# 150 deg, plant seed 3: 9 such steps, measured in docs/nmpc.md). Budgeted in simulations only.
python3 - "$tmp/box5.json" <<'PY'
import json, sys
paper = {"mu1": [9.63318e-4, 1.22604e-3], "mu2": [2.19585e-3, 2.79471e-3], "mu3": [7.227e-4, 8.833e-4],
         "mu4": [1.08271e-3, 1.37799e-3], "mug": [6.24299e-2, 8.44641e-2], "fv1": [0.043012, 0.13002],
         "fv2": [0.000454, 0.001174]}
box = {k: [(a + b) / 2 - 0.025 * (b - a), (a + b) / 2 + 0.025 * (b - a)] for k, (a, b) in paper.items()}
json.dump({"model": "furuta-pendulum", "parameters": box}, open(sys.argv[1], "w"))
PY
for fb in tail baseline; do
  expect 0 "control --fallback $fb" -- "$vnmpc" -q control --params "$tmp/box5.json" --plant-seed 3 --y0=0,0,2.6005:2.618,0 --t-end 1 --time-budget 0 --fallback $fb --no-png --out "$tmp/ctl_$fb"
done
python3 - "$tmp/ctl_tail" "$tmp/ctl_baseline" <<'PY' && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control --fallback tail: covered steps"; }
import csv, json, sys
for d in sys.argv[1:]:
    s = json.load(open(d + "/summary.json"))
    rows = list(csv.DictReader(open(d + "/closed_loop.csv")))
    assert s["proved_steps"] + s["tail_steps"] + s["uncovered_steps"] == s["steps"] == len(rows), s
    tail = [r for r in rows if r["covered"] == "1" and r["proved"] == "0"]
    assert len(tail) == s["tail_steps"], (len(tail), s)
    for r in rows:
        t, until = float(r["t"]), float(r["covered_until"])
        assert (until >= t + 0.016 - 1e-12) if r["covered"] == "1" else until == t, r
    assert s["guarantee_checks"]["plan_escapes"] == 0, s
    if d.endswith("tail"):
        assert s["tail_steps"] > 0, s
        tail_uncovered = s["uncovered_steps"]
    else:
        assert s["tail_steps"] == 0 and s["uncovered_steps"] > tail_uncovered, s
PY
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
