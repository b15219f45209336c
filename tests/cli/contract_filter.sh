# Sourced by cli_contract.sh: vnmpc filter and vnmpc dsp, the bad-input matrix.
rec="$tmp/rec.csv"
awk 'BEGIN { print "t,y1,y3,tau"; for (i = 0; i < 300; i++) printf "%.2f,%.6f,%.6f,0.1\n", i * 0.01, 0.001 * sin(i / 30), 0.002 * cos(i / 20) }' >"$rec"
expect 0 "filter a recording" -- "$vnmpc" -q filter "$rec" --out "$tmp/filt.csv"
head -1 "$tmp/filt.csv" | grep -q "^t,y1_q,y1_q_lo,y1_q_hi,y1_dq,y1_dq_lo,y1_dq_hi,y1_ddq,y1_ddq_lo,y1_ddq_hi,y3_q" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: FILT.csv header"; }
check_bad() {  # check_bad NAME CONTENT PATTERN
  printf '%b' "$2" >"$tmp/badrec.csv"
  rm -f "$tmp/badout.csv"
  expect 2 "filter $1" -- "$vnmpc" filter "$tmp/badrec.csv" --out "$tmp/badout.csv"
  expect_one_line "filter $1"
  grep -q "$3" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: filter $1 message: $(cat "$tmp/err")"; }
  [ ! -e "$tmp/badout.csv" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: filter $1 wrote output"; }
}
check_bad "empty file" "" "badrec.csv:1:1: empty file"
check_bad "header only" "t,y1,y3,tau\n" "badrec.csv:2:1: no data rows"
check_bad "missing column" "t,y1,tau\n0,0,0\n" "badrec.csv:1:1: missing column 'y3'"
check_bad "short row" "t,y1,y3,tau\n0,0,0,0\n0.01,0,0\n" "badrec.csv:3:"
check_bad "NaN" "t,y1,y3,tau\n0,0,nan,0\n" "badrec.csv:2:5: NaN"
check_bad "text in a number" "t,y1,y3,tau\n0,0,zero,0\n" "badrec.csv:2:5: expected a number"
check_bad "overflow" "t,y1,y3,tau\n0,1e400,0,0\n" "badrec.csv:2:3: number out of range"
check_bad "time not increasing" "t,y1,y3,tau\n0,0,0,0\n0,0,0,0\n" "badrec.csv:3:1: time not increasing"
check_bad "a reading no recording holds" "t,y1,y3,tau\n0,0,1e308,0\n" "badrec.csv:2:5: expected a number within +-1e+15 in column 'y3'"
check_bad "binary junk" "\x01\x02\xff\xfe,\x00\n" "badrec.csv:1:"
printf 't,y1,y3,tau\n0,0,0,0\n0.01,0,0,0\n0.02,0,0,0\n' >"$tmp/huge.csv"
printf '{"encoder_cpr": 1e999}\n' >"$tmp/huge.meta.json"
expect 2 "filter a sidecar number beyond double's range" -- "$vnmpc" filter "$tmp/huge.csv" --out "$tmp/huge_out.csv"
expect_one_line "filter a sidecar number beyond double's range"
grep -q "huge.meta.json:1:17: expected a number within double's range" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sidecar overflow message: $(cat "$tmp/err")"; }
# A sidecar's bad value is named where it is: its line and column, not 1:1.
printf '{\n  "kt": 0.042,\n  "encoder_cpr_y3": 2\n}\n' >"$tmp/huge.meta.json"
expect 2 "filter a sidecar encoder of 2 counts" -- "$vnmpc" filter "$tmp/huge.csv" --out "$tmp/huge_out.csv"
expect_one_line "filter a sidecar encoder of 2 counts"
grep -q 'huge.meta.json:3:21: expected at least 4 counts per revolution for "encoder_cpr_y3"' "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sidecar cpr message: $(cat "$tmp/err")"; }
printf '{"actuator":  "steam"}\n' >"$tmp/huge.meta.json"
expect 2 "filter a sidecar's unknown actuator" -- "$vnmpc" filter "$tmp/huge.csv" --out "$tmp/huge_out.csv"
grep -q 'huge.meta.json:1:15: ' "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sidecar actuator position: $(cat "$tmp/err")"; }
[ ! -e "$tmp/huge_out.csv" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: a bad sidecar wrote output"; }
expect 2 "filter missing file" -- "$vnmpc" filter "$tmp/none.csv" --out "$tmp/x.csv"
grep -q "none.csv:1:1: cannot open" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: missing file message"; }
expect 2 "filter too short" -- "$vnmpc" filter "$tmp/in.csv" --out "$tmp/x.csv"
expect 2 "filter unknown format" -- "$vnmpc" filter "$rec" --format nope --out "$tmp/x.csv"
expect 2 "filter refuses to overwrite its input" -- "$vnmpc" filter "$rec" --out "$rec"
expect 2 "filter at a cut-off the readings refute" -- "$vnmpc" filter "$src/data/identification.csv" --cutoff 5 --out "$tmp/low.csv"
expect_one_line "filter at a cut-off the readings refute"
[ ! -e "$tmp/low.csv" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: filter wrote output for a refuted cut-off"; }
expect 0 "dsp differentiator" -- "$vnmpc" -q dsp differentiator --numtaps 21 --fs 100 --pass 10 --stop 20
[ "$(wc -l <"$tmp/out")" -eq 21 ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: 21 taps printed"; }
expect 2 "dsp differentiator bad bands" -- "$vnmpc" dsp differentiator --numtaps 21 --fs 100 --pass 30 --stop 20
expect 0 "dsp lowpass" -- "$vnmpc" -q dsp lowpass --order 4 --cutoff 5 --fs 100 --in "$rec" --out "$tmp/lp.csv"
head -1 "$tmp/lp.csv" | grep -qx "t,y1,y3,tau" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: dsp lowpass keeps the header"; }
qube="$src/../shared/data/qube-servo2/train"
if [ -d "$qube" ]; then
  for f in "$qube"/*.csv; do
    expect 0 "filter qube-servo2 $(basename "$f")" -- "$vnmpc" -q filter "$f" --format qube-servo2 --out "$tmp/q.csv"
  done
else
  echo "skip: $qube is absent"
fi
