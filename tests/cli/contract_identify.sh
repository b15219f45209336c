# Sourced by cli_contract.sh: vnmpc identify.
expect 0 "identify the bundled recording" -- "$vnmpc" -q identify "$src/data/identification.csv" --out "$tmp/id" --max-seconds 1 --oe-seconds 5
for f in sivia.json lsmi.json table1.md table1.csv paving_mu4_mug.png paving_fv1_fv2.png; do
  [ -s "$tmp/id/$f" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify wrote $f"; }
done
grep -q '"status"' "$tmp/id/sivia.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sivia.json status"; }
# The integrated rows and the disturbance torques the box was identified under are stated.
grep -q '"integral_rows"' "$tmp/id/sivia.json" && grep -q '"disturbance_torque"' "$tmp/id/sivia.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sivia.json integral_rows / disturbance_torque"; }
# The identified set within the box: its rows last, one per line; coverage cuts pieces of it, or of
# the box with --constraints off; a malformed row is bad input naming its line.
grep -q '^  "constraints": {$' "$tmp/id/sivia.json" && grep -q '^      \[[-0-9]' "$tmp/id/sivia.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sivia.json constraints"; }
for c in on off; do
  expect 0 "coverage of the identified set, constraints $c" -- "$vnmpc" -q coverage --params "$tmp/id/sivia.json" "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 2 --constraints "$c" --json
done
row=$(grep -n '^      \[[-0-9]' "$tmp/id/sivia.json" | sed -n 2p | cut -d: -f1)
sed "${row}s/^      \[/      [\"x\", /" "$tmp/id/sivia.json" >"$tmp/bad_rows.json"
expect 2 "coverage with a malformed constraints row" -- "$vnmpc" coverage --params "$tmp/bad_rows.json" "$data/scenario_b.csv" --max-pieces 1
expect_one_line "coverage with a malformed constraints row"
grep -q "bad_rows.json:$row:7: \"constraints\" row 2: expected" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: malformed row message: $(cat "$tmp/err")"; }
# A row no parameter of the box satisfies (mu1 = 1 kg m^2): bad input, not a vacuous tube.
sed "${row}s/^      \[.*\]/      [1.0,1.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,-1.0,-1.0]/" "$tmp/id/sivia.json" >"$tmp/refuting_row.json"
expect 2 "coverage with a box its constraints refute" -- "$vnmpc" coverage --params "$tmp/refuting_row.json" "$data/scenario_b.csv" --max-pieces 1
grep -q "refuting_row.json: its constraints refute every parameter of its box" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: refuted box message: $(cat "$tmp/err")"; }
expect 2 "coverage bad --constraints" -- "$vnmpc" coverage --params "$tmp/id/sivia.json" "$data/scenario_b.csv" --constraints maybe
expect_one_line "coverage bad --constraints"
expect 2 "identify bad integral windows" -- "$vnmpc" identify "$src/data/identification.csv" --out "$tmp/id7" --integral-windows 0.2,0
expect_one_line "identify bad integral windows"
[ ! -e "$tmp/id7" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify wrote output for bad integral windows"; }
# The identified box and point feed the validated simulation as they are (JSON numbers).
# (A box that holds a singular mass matrix cannot be simulated: exit 1 with the reason; what
# matters here is that the file is accepted, not refused as bad input.)
"$vnmpc" -q simulate --params "$tmp/id/sivia.json" --y0 0,0,0.5,0 --tau 0 --t-end 0.02 --out "$tmp/tube_sivia.csv" 2>"$tmp/err"
[ $? -ne 2 ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: simulate refused identify's box: $(cat "$tmp/err")"; }
expect 0 "simulate with identify's LSMI point" -- "$vnmpc" -q simulate --params "$tmp/id/lsmi.json" --y0 0,0,0.5,0 --tau 0 --t-end 0.5 --out "$tmp/tube_lsmi.csv"
grep -q '"mu1": \[$' "$tmp/id/sivia.json" && grep -q '^      [0-9]' "$tmp/id/sivia.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sivia.json bounds are numbers"; }
# A torque offset that no parameter explains: an answer (exit 1, the samples named), not a crash.
awk -F, 'NR == 1 { print; next } { printf "%s,%s,%s,%.17g\n", $1, $2, $3, $4 + 5 }' "$src/data/identification.csv" >"$tmp/offset.csv"
cp "$src/data/identification.meta.json" "$tmp/offset.meta.json"
expect 1 "identify inconsistent data" -- "$vnmpc" -q identify "$tmp/offset.csv" --out "$tmp/id2" --max-seconds 2 --model-error 0.002,0.0005 --method idm
grep -q "inconsistent: .*most violated" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: inconsistent names samples: $(cat "$tmp/err")"; }
# A pendulum at rest: nothing to fit, so least squares is rank deficient (Ceres logs it
# through glog whatever its options say). The program keeps standard error its own...
awk 'BEGIN { print "t,y1,y3,tau"; for (i = 0; i < 1000; i++) printf "%.3f,0,0,0\n", i * 0.002 }' >"$tmp/rest.csv"
expect 0 "identify a recording at rest" -- "$vnmpc" -q identify "$tmp/rest.csv" --out "$tmp/id_rest" --method idm --max-seconds 1
[ ! -s "$tmp/err" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify at rest wrote to standard error: $(head -3 "$tmp/err")"; }
# ...and the report says least squares did not determine its point.
grep -q "LSMI is rank deficient: its Jacobian has rank [01] of 7" "$tmp/id_rest/table1.md" && grep -q '"rank": [01],' "$tmp/id_rest/lsmi.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify at rest: the rank deficiency reported"; }
expect 2 "identify bad model error" -- "$vnmpc" identify "$src/data/identification.csv" --out "$tmp/id3" --model-error -1
expect 2 "identify missing recording" -- "$vnmpc" identify "$tmp/none.csv" --out "$tmp/id4"
expect 2 "identify bad method" -- "$vnmpc" identify "$src/data/identification.csv" --out "$tmp/id5" --method best
expect_one_line "identify bad method"
# A cut-off below the motion's band: the readings themselves refute the filters' bounds, so
# nothing is identified from them (exit 2, the file, line and column of the widest miss).
expect 2 "identify a cut-off the readings refute" -- "$vnmpc" identify "$src/data/identification.csv" --out "$tmp/id6" --cutoff 6
expect_one_line "identify a cut-off the readings refute"
grep -q "identification.csv:[0-9]*:2: the filtered y1 misses the reading by .* raise --cutoff" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: refuted cut-off message: $(cat "$tmp/err")"; }
[ ! -e "$tmp/id6" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify wrote output for a refuted cut-off"; }
# A held white-noise voltage (a scipy simulation): the filters' bounds are refuted at every
# sample, and the held-input rows are what identifies it; sivia.json states their
# acceleration bound and the disturbance torques for recordings like it, which coverage takes.
wn="$src/tests/identify/fixtures/white_noise_100hz.csv"
expect 0 "identify a held white-noise voltage" -- "$vnmpc" identify "$wn" --out "$tmp/id_wn" --method idm
grep -q '"held_input"' "$tmp/id_wn/sivia.json" && grep -q '"disturbance_torque_held_input"' "$tmp/id_wn/sivia.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: sivia.json held_input / disturbance_torque_held_input"; }
grep -q "held-input rows, sound if between samples |ddq1| <= " "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify says what the held-input rows assume"; }
expect 0 "coverage of a held white-noise voltage" -- "$vnmpc" coverage --params "$tmp/id_wn/sivia.json" "$wn" --y0=-1:1,-0.01:0.01,-1:1,-0.01:0.01 --horizon 0.16 --max-pieces 1 --json
grep -q "the tubes take the parameter file's held-input disturbance torques" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage takes the held-input torques: $(head -3 "$tmp/err")"; }
python3 - "$tmp/out" "$tmp/id_wn/sivia.json" <<'PY' && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --json states the held-input torques it took"; }
import json, sys
got = json.load(open(sys.argv[1]))['recordings'][0]['disturbance_torque']
want = json.load(open(sys.argv[2]))['disturbance_torque_held_input']
sys.exit(0 if got == [want['arm'], want['pendulum']] else 1)
PY
expect 0 "identify a held white-noise voltage, held-input rows off" -- "$vnmpc" identify "$wn" --out "$tmp/id_wn_off" --method idm --held-acceleration off
! grep -q '"held_input"' "$tmp/id_wn_off/sivia.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: --held-acceleration off still built held-input rows"; }
# A bound the readings refute (they prove a mean |ddq1| of 30 rad/s^2 there): bad input, named.
expect 2 "identify --held-acceleration the readings refute" -- "$vnmpc" -q identify "$wn" --out "$tmp/id_wn_low" --held-acceleration 10,10
expect_one_line "identify --held-acceleration the readings refute"
grep -q "white_noise_100hz.csv:[0-9]*:[23]: --held-acceleration: the readings' second difference here proves a mean |ddq[12]| of at least" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: refuted --held-acceleration message: $(cat "$tmp/err")"; }
[ ! -e "$tmp/id_wn_low" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify wrote output for a refuted --held-acceleration"; }
for bad in 1 -1,5 0,5 x,1 1,2,3; do
  expect 2 "identify --held-acceleration $bad" -- "$vnmpc" identify "$wn" --out "$tmp/id_wn_bad" --held-acceleration "$bad"
  expect_one_line "identify --held-acceleration $bad"
  grep -q -- "--held-acceleration" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: --held-acceleration $bad: the message names the option: $(cat "$tmp/err")"; }
  [ ! -e "$tmp/id_wn_bad" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify wrote output for --held-acceleration $bad"; }
done
# The arm's spring (furuta-pendulum+spring): identify --arm-spring writes the spring model's set
# with ks, coverage reads it, and the commands whose model has no spring refuse it by name.
sp="$src/tests/identify/fixtures/spring_100hz.csv"
expect 0 "identify --arm-spring" -- "$vnmpc" identify "$sp" --out "$tmp/id_sp" --method idm --arm-spring 0.02
python3 - "$tmp/id_sp/sivia.json" "$tmp/id_sp/lsmi.json" <<'PY' && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify --arm-spring: sivia.json's model and ks"; }
import json, sys
s, l = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
ks = s['parameters']['ks']
ok = s['model'] == l['model'] == 'furuta-pendulum+spring' and 0 < ks[0] <= 2e-3 <= ks[1]
sys.exit(0 if ok and 'ks' in l['parameters'] else 1)
PY
grep -q "^| ks | N\*m/rad |" "$tmp/id_sp/table1.md" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: table1.md has no ks row"; }
expect 0 "coverage of the spring model's truth" -- "$vnmpc" coverage --params "${sp%.csv}.truth.json" "$sp" --y0=0,0,0,0 --horizon 0.16 --max-pieces 1 --json
python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['recordings'][0]; sys.exit(0 if r['n_t'] == 1500 and r['n_q'] == r['n_t'] else 1)" "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage of the spring model: $(cat "$tmp/out")"; }
for bad in 0 -1 nan; do
  expect 2 "identify --arm-spring $bad" -- "$vnmpc" identify "$sp" --out "$tmp/id_sp_bad" --arm-spring "$bad"
  expect_one_line "identify --arm-spring $bad"
  grep -q -- "--arm-spring: expected" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: --arm-spring $bad message: $(cat "$tmp/err")"; }
  [ ! -e "$tmp/id_sp_bad" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify wrote output for --arm-spring $bad"; }
done
expect 2 "identify --arm-spring with a spring prior" -- "$vnmpc" identify "$sp" --out "$tmp/id_sp_bad" --prior "$tmp/id_sp/sivia.json" --arm-spring 0.01
expect_one_line "identify --arm-spring with a spring prior"
[ ! -e "$tmp/id_sp_bad" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: identify wrote output for --arm-spring with a spring prior"; }
expect 0 "control on the spring model" -- "$vnmpc" -q control --params "${sp%.csv}.truth.json" --y0 0,0,0,0 --t-end 0.032 --no-png --out "$tmp/ctl_sp"
grep -q '"steps": 2' "$tmp/ctl_sp/summary.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control on the spring model: summary.json"; }
expect 2 "control, a plant of the other model" -- "$vnmpc" control --params "${sp%.csv}.truth.json" --plant-params paper --y0 0,0,0,0 --t-end 0.032 --no-png --out "$tmp/ctl_sp2"
expect_one_line "control, a plant of the other model"
[ ! -e "$tmp/ctl_sp2" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: control wrote output for a plant of the other model"; }
