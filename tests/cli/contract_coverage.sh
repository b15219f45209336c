# Sourced by cli_contract.sh: vnmpc coverage.
data="$src/data"
# The paper's box released at rest in scenario (b): one piece, sound, so 100 % of what it reaches.
expect 0 "coverage json" -- "$vnmpc" -q coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 1 --json
grep -q '"coverage_percent": 100' "$tmp/out" && grep -q '"t_reached"' "$tmp/out" && grep -q '"pieces": 1' "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --json fields"; sed 's/^/    /' "$tmp/out" | head -20; }
grep -q '"energy_bound"' "$tmp/out" && grep -q '"t_to": 4' "$tmp/out" && ! grep -q '"n_t": 2000' "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --json: the energy's level set past the tube"; sed 's/^/    /' "$tmp/out" | head -30; }
expect 0 "coverage energy bound off" -- "$vnmpc" -q coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 1 --energy-bound off --json
! grep -q '"t_to": 4' "$tmp/out" && grep -q '"n_t": 0,' "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --energy-bound off: no level set"; sed 's/^/    /' "$tmp/out" | head -30; }
expect 2 "coverage bad energy bound" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --energy-bound maybe
expect_one_line "coverage bad energy bound"
expect 0 "coverage png" -- "$vnmpc" -q coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 1 --png "$tmp/cov"
[ -s "$tmp/cov/coverage_scenario_b.png" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --png wrote its figure"; }
grep -q "| 100 % |" "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage table row"; }
expect 2 "coverage negative horizon" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --horizon -1
expect_one_line "coverage negative horizon"
# --y0 with --horizon: restarts from the guaranteed observer run from --y0 (sound, so 100 % of
# what they reach); a --y0 of the wrong size is bad usage.
expect 0 "coverage y0 with horizon" -- "$vnmpc" -q coverage --params "$data/scenario_b.truth.json" "$data/scenario_b.csv" --horizon 0.16 --y0 0,0,0.8716:0.8732,0 --model-error 0.01,0.001 --json
grep -q '"coverage_percent": 100' "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --y0 --horizon"; sed 's/^/    /' "$tmp/out" | head -20; }
expect 2 "coverage y0 of 3 components" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --horizon 0.16 --y0 0,0,0
expect_one_line "coverage y0 of 3 components"
expect 2 "coverage missing params file" -- "$vnmpc" coverage --params "$tmp/none.json" "$data/scenario_b.csv" --png "$tmp/cov2"
grep -q "none.json:1:1:" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage params error names file:line:col"; }
[ ! -e "$tmp/cov2" ] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage error wrote output"; }
expect 2 "coverage bad integrator option" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --input-symbols 0
expect_one_line "coverage bad integrator option"
expect 2 "coverage bad fold" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --fold newest
expect_one_line "coverage bad fold"
expect 2 "coverage no horizon pieces" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --horizon 0.16 --horizon-pieces 0
expect_one_line "coverage no horizon pieces"
expect 2 "coverage restart without horizon" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --restart-every 0.016
expect_one_line "coverage restart without horizon"
expect 2 "coverage bad cut" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --cut sideways
expect_one_line "coverage bad cut"
# Two pieces cut by share and by relative width: both sound, so 100 % of what they reach.
for cut in share widest; do
  expect 0 "coverage cut $cut" -- "$vnmpc" -q coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 2 --cut "$cut" --json
  grep -q '"coverage_percent": 100' "$tmp/out" && grep -q '"pieces": 2' "$tmp/out" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --cut $cut"; sed 's/^/    /' "$tmp/out" | head -20; }
done
# A paving written to a checkpoint and resumed: the same as one run to 4 pieces.
expect 0 "coverage checkpoint" -- "$vnmpc" -q coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 2 --checkpoint "$tmp/paving.json" --json
grep -q '"format":"vnmpc-paving"' "$tmp/paving.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --checkpoint wrote the paving"; }
expect 0 "coverage resume" -- "$vnmpc" -q coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 4 --resume "$tmp/paving.json" --json
grep -v '"seconds"' "$tmp/out" >"$tmp/resumed.json"
expect 0 "coverage straight to 4 pieces" -- "$vnmpc" -q coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 4 --json
grep -v '"seconds"' "$tmp/out" | cmp -s - "$tmp/resumed.json" && grep -q '"pieces": 4' "$tmp/resumed.json" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --resume ends as one run"; diff "$tmp/resumed.json" <(grep -v '"seconds"' "$tmp/out") | head -10; }
expect 2 "coverage resume for another y0" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8733,0 --max-pieces 4 --resume "$tmp/paving.json"
expect_one_line "coverage resume for another y0"
grep -q "paving.json:1:" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --resume mismatch names file:line:col"; cat "$tmp/err"; }
printf '{"format": "vnmpc-paving", "version": 1,\n "pieces": [' >"$tmp/broken.json"
expect 2 "coverage resume of broken JSON" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --resume "$tmp/broken.json"
expect_one_line "coverage resume of broken JSON"
grep -q "broken.json:2:" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --resume broken JSON names file:line:col"; cat "$tmp/err"; }
expect 2 "coverage checkpoint over its own resume" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --resume "$tmp/paving.json" --checkpoint "$tmp/paving.json"
expect_one_line "coverage checkpoint over its own resume"
expect 2 "coverage checkpoint with horizon" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --horizon 0.16 --checkpoint "$tmp/h.json"
expect_one_line "coverage checkpoint with horizon"
sed 's/"reached":[0-9]*/"reached":0/' "$tmp/paving.json" >"$tmp/edited.json"
expect 2 "coverage resume of an edited paving" -- "$vnmpc" coverage --params paper "$data/scenario_b.csv" --y0 0,0,0.8716:0.8732,0 --max-pieces 4 --resume "$tmp/edited.json"
expect_one_line "coverage resume of an edited paving"
grep -q "checksum" "$tmp/err" && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: coverage --resume of an edited paving names its checksum"; cat "$tmp/err"; }
