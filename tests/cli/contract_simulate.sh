# Sourced by cli_contract.sh: vnmpc simulate and vnmpc bench.
expect 0 "simulate B1p-like" -- "$vnmpc" -q simulate --params paper --y0 0,0,-1.7453:-1.7443,0 --tau 0 --t-end 0.05 --out "$tmp/tube.csv"
head -1 "$tmp/tube.csv" | grep -qx "t_lo,t_hi,y1_lo,y1_hi,y2_lo,y2_hi,y3_lo,y3_hi,y4_lo,y4_hi,y1_end_lo,y1_end_hi,y2_end_lo,y2_end_hi,y3_end_lo,y3_end_hi,y4_end_lo,y4_end_hi" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: TUBE.csv header"; }
[ "$(wc -l <"$tmp/tube.csv")" -gt 2 ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: TUBE.csv rows"; }
expect 2 "simulate bad y0" -- "$vnmpc" simulate --y0 0,0,x,0 --tau 0 --t-end 1 --out "$tmp/bad.csv"
expect_one_line "simulate bad y0"
[ ! -e "$tmp/bad.csv" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: bad input wrote output"; }
expect 2 "simulate wrong count" -- "$vnmpc" simulate --y0 0,0,0 --tau 0 --t-end 1 --out "$tmp/bad.csv"
expect_one_line "simulate wrong count"
expect 2 "simulate missing params file" -- "$vnmpc" simulate --params "$tmp/none.json" --y0 0,0,0,0 --tau 0 --t-end 1 --out "$tmp/bad.csv"
grep -q "none.json:1:1:" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: params error names file:line:col"; }
printf 't,tau\n0,0.1\n0.01,abc\n' >"$tmp/in.csv"
expect 2 "simulate bad input csv" -- "$vnmpc" simulate --y0 0,0,0,0 --input "$tmp/in.csv" --t-end 0.02 --out "$tmp/bad.csv"
grep -q "in.csv:3:6:" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: csv error names file:line:col"; }
printf 't,tau\n0,0.1\n0.01,0.2\n' >"$tmp/in.csv"
expect 0 "simulate recorded input" -- "$vnmpc" -q simulate --params paper --y0 0,0,0,0 --input "$tmp/in.csv" --t-end 0.02 --out "$tmp/tube2.csv"
expect 2 "simulate refuses to overwrite its input" -- "$vnmpc" -q simulate --params paper --y0 0,0,0,0 --input "$tmp/in.csv" --t-end 0.02 --out "$tmp/in.csv"
grep -q "^t,tau" "$tmp/in.csv" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: input was overwritten"; }
# An input beyond the recordings' +-1e15 is refused where it stands; so is a half-width that is
# negative or not a number (before: an interval with lo > hi, the option not named).
printf 't,tau\n0,0.1\n0.01,-7.7e306\n' >"$tmp/in_big.csv"
expect 2 "simulate input beyond 1e15" -- "$vnmpc" -q simulate --y0 0,0,0,0 --input "$tmp/in_big.csv" --t-end 0.02 --out "$tmp/bad.csv"
grep -q "in_big.csv:3:6: expected a number within" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: input limit names file:line:col: $(cat "$tmp/err")"; }
for e in -1 nan; do
  expect 2 "simulate --input-uncertainty $e" -- "$vnmpc" -q simulate --y0 0,0,0,0 --input "$tmp/in.csv" --input-uncertainty "$e" --t-end 0.02 --out "$tmp/bad.csv"
  grep -q -- "--input-uncertainty" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: --input-uncertainty $e named: $(cat "$tmp/err")"; }
done
[ ! -e "$tmp/bad.csv" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: refused input wrote output"; }
expect 1 "simulate that cannot be validated" -- "$vnmpc" -q simulate --params paper --y0 0,0,0,0 --tau -8.05:8.05 --t-end 0.1 --out "$tmp/tube3.csv"
grep -q "validation failed" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: exit 1 says why"; }
expect 2 "bench unknown problem" -- "$vnmpc" bench --only B9
expect 0 "bench json" -- "$vnmpc" -q bench --json --only B3 --min-seconds 0
grep -q '"problem":"B3"' "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: bench --json line"; }
# Both flow forms give a sound tube of the same problem; an unknown one is a usage error.
expect 0 "simulate mean-value flow" -- "$vnmpc" -q simulate --params paper --y0 0,0,-1.7453:-1.7443,0 --tau 0 --t-end 0.05 --flow mean-value --out "$tmp/tube_mv.csv"
expect 2 "simulate bad flow" -- "$vnmpc" simulate --y0 0,0,0,0 --tau 0 --t-end 1 --flow taylor --out "$tmp/bad.csv"
expect_one_line "simulate bad flow"
printf '{"model": "furuta-pendulum", "parameters": {"mu1": [0.001094679, 0.001094679], "mu2": [0.00249528, 0.00249528], "mu3": [0.000803, 0.000803], "mu4": [0.00123035, 0.00123035], "mug": [0.073447, 0.073447], "fv1": [0.086516, 0.086516], "fv2": [0.000814, 0.000814]}}\n' >"$tmp/mid.json"
# B1p's end box at 4 s (a --times row) is thinner than 1e-11 in y3.
expect 0 "simulate B1p with --times" -- "$vnmpc" -q simulate --params "$tmp/mid.json" --y0 0,0,-1.7453292519943295,0 --tau 0 --t-end 4 --times 1,4 --out "$tmp/b1p.csv"
awk -F, '$1 == 4 && $2 == 4 { w = $16 - $15; ok = (w >= 0 && w <= 1e-11) } END { exit ok ? 0 : 1 }' "$tmp/b1p.csv" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: B1p end box at 4 s wider than 1e-11"; }
