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
