#!/usr/bin/env python3
"""Mutated input files and option values, run through the CLI as a user would.

Each case writes a mutated copy of a valid input (recording, sidecar, parameter file, input CSV,
paving checkpoint, or an option value) and runs one subcommand on it. Whatever the input, the
CLI must end with status 0, 1 (could not do it) or 2 (bad input), with no sanitizer report, no
library exception text (nlohmann's "[json.exception", the standard library's), and, for bad
input, one line on standard error that names what to fix and no output written. The cases are
drawn from a fixed seed, so a failure can be replayed (on a machine with the same files: the
QUBE recordings beside the checkout add cases of their own reader); the failing case's files
and command are kept.

    fuzz_inputs.py VNMPC SOURCE_DIR [--cases N] [--seed S] [--keep DIR]

(2026-12-23: the first run found a number beyond double's range in a JSON file reported as
nlohmann's out_of_range, status 1, with no file, line or column.)
"""
import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile

TOKENS = ['nan', 'inf', '-inf', '1e308', '-1e308', '1e999', '-5e400', '1e-320', '', ',', '"',
          '\n', '0', '-0', 'x', '[', ']', '{', '}', 'null', '  ', '\r\n', '\x00', '\xff', ':', '-1']
VALUES = ['nan', 'inf', '-inf', '0', '-1', '1e308', '1e-320', '-0', '3', '0.5', '1e9', 'x', '',
          '1:0', '0:1', 'nan:1', '1,2', '-1e-9', '2147483648', '-2147483649', '0.0001']
Y0 = ['0,0,1,0', '0,0,nan,0', '0,0,1', '0,0,1,0,0', '1:0,0,0,0', '0,0,-inf:inf,0', '0,0,1e308,0',
      ',,,', '0,0,0:1e-300,0', 'a,b,c,d', '0,0,-1.7457:-1.7449,0']
# Text an uncaught library exception would print instead of a message of ours.
LIBRARY_TEXT = ['[json.exception', 'basic_string', 'vector::', 'std::', 'stoi', 'stod',
                'terminate called', 'runtime error:', 'Sanitizer', 'Aborted', 'core dumped']


NUMBERS = ['0', '-0', '-1', '1e308', '-1e308', '1e-320', '1e30', '-1e30', '3', '1e-9', '12345',
           '0.5', '-0.5']
NUMBER = re.compile(r'-?\d+(\.\d*)?([eE][-+]?\d+)?')


def mutate(rng, text, edits=None):
    """Half the time a few edits that break the syntax, half the time a few numbers replaced by
    others that parse (so the files get past their parsers to the checks of what they mean)."""
    if rng.random() < 0.5:
        spans = [m.span() for m in NUMBER.finditer(text)]
        for start, end in sorted(rng.sample(spans, min(len(spans), rng.randint(1, 3))),
                                 reverse=True):
            text = text[:start] + rng.choice(NUMBERS) + text[end:]
        return text
    s = list(text)
    for _ in range(edits or rng.randint(1, 4)):
        i = rng.randrange(len(s) + 1)
        op = rng.random()
        if op < 0.3 and s:
            del s[i:i + rng.randint(1, 20)]
        elif op < 0.7:
            s[i:i] = list(rng.choice(TOKENS))
        elif op < 0.85 and s:
            s[i:i + 1] = list(rng.choice(TOKENS))
        else:
            s = s[:i]
    return ''.join(s)


def head(text, lines):
    return '\n'.join(text.split('\n')[:lines]) + '\n'


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('vnmpc')
    ap.add_argument('source')
    ap.add_argument('--cases', type=int, default=int(os.environ.get('VNMPC_FUZZ_CASES', '60')))
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--keep', default=None, help='folder for the failing cases (default: a temp)')
    a = ap.parse_args()
    a.vnmpc = os.path.abspath(a.vnmpc)
    rng = random.Random(a.seed)
    data = os.path.join(a.source, 'data')
    recording = open(os.path.join(data, 'scenario_a.csv')).read()
    meta = open(os.path.join(data, 'scenario_a.meta.json')).read()
    truth = json.load(open(os.path.join(data, 'scenario_a.truth.json')))
    point = json.dumps({'model': 'furuta-pendulum', 'parameters': truth['parameters']}, indent=2)
    box = json.dumps({'model': 'furuta-pendulum', 'parameters': {
        k: [v[0] * 0.98, v[1] * 1.02] for k, v in truth['parameters'].items()}}, indent=2)
    # The model with the arm's spring: the same point and ks.
    spring = json.dumps({'model': 'furuta-pendulum+spring', 'parameters': dict(
        truth['parameters'], ks=[0.002, 0.002])}, indent=2)
    # A held white-noise voltage (scipy): identify builds the arm's held-input rows on it.
    fixtures = os.path.join(a.source, 'tests', 'identify', 'fixtures')
    noise = open(os.path.join(fixtures, 'white_noise_100hz.csv')).read()
    noise_meta = open(os.path.join(fixtures, 'white_noise_100hz.meta.json')).read()
    # The Quanser files' own reader, where the real recordings sit beside the checkout.
    qube_dir = os.path.join(a.source, '..', 'shared', 'data', 'qube-servo2', 'validation')
    qube = None
    if os.path.isdir(qube_dir):
        names = sorted(n for n in os.listdir(qube_dir) if n.endswith('.csv'))
        qube = open(os.path.join(qube_dir, names[0])).read() if names else None
    work = tempfile.mkdtemp(prefix='vnmpc-fuzz-')
    keep = a.keep or os.path.join(work, 'failed')

    def case():
        kind = rng.choice(['recording', 'recording', 'sidecar', 'params', 'params', 'input',
                           'coverage', 'resume', 'options', 'options', 'options', 'prior'])
        files, args = {}, []
        if kind == 'recording' and qube is not None and rng.random() < 0.3:
            files = {'q.csv': mutate(rng, head(qube, 200))}
            args = rng.choice([['filter', '--format', 'qube-servo2', '@q.csv', '--out', '@o.csv'],
                               ['identify', '--format', 'qube-servo2', '@q.csv', '--out', '@id',
                                '--method', 'idm', '--max-seconds', '1'],
                               ['coverage', '--format', 'qube-servo2', '--params', '@p.json',
                                '@q.csv', '--horizon', '0.05', '--horizon-pieces', '1']])
            files['p.json'] = point
        elif kind == 'recording':  # identify needs the whole 4 s (segments shorter are refused)
            files = {'r.csv': mutate(rng, head(recording, rng.choice([30, 200, 600, 2001]))),
                     'r.meta.json': meta}
            args = rng.choice([['filter', '@r.csv', '--out', '@o.csv'],
                               ['identify', '@r.csv', '--out', '@id', '--method', 'idm',
                                '--max-seconds', '1', '--integral-windows', 'none']])
        elif kind == 'sidecar':
            files = {'r.csv': head(recording, 200), 'r.meta.json': mutate(rng, meta)}
            args = ['filter', '@r.csv', '--out', '@o.csv']
        elif kind == 'params':
            files = {'p.json': mutate(rng, rng.choice([point, box, spring]))}
            args = rng.choice([
                ['simulate', '--params', '@p.json', '--y0', '0,0,1,0', '--t-end', '0.05', '--out',
                 '@t.csv'],
                ['control', '--params', '@p.json', '--y0', '0,0,0,0', '--t-end', '0.03', '--out',
                 '@run']])
        elif kind == 'prior':  # a parameter file in another role: identify's prior, the plant
            files = {'p.json': point, 'q.json': mutate(rng, rng.choice([point, box, spring])),
                     'r.csv': recording, 'r.meta.json': meta}
            args = rng.choice([
                ['identify', '@r.csv', '--out', '@id', '--method', 'idm', '--max-seconds', '1',
                 '--integral-windows', 'none', '--prior', '@q.json'],
                ['control', '--params', '@p.json', '--plant-params', '@q.json', '--y0', '0,0,0,0',
                 '--t-end', '0.03', '--out', '@run']])
        elif kind == 'input':
            rows = ''.join(f'{i * 0.01},{rng.uniform(-0.1, 0.1)}\n' for i in range(10))
            files = {'p.json': point, 'in.csv': mutate(rng, 't,tau\n' + rows)}
            args = ['simulate', '--params', '@p.json', '--y0', '0,0,1,0', '--input', '@in.csv',
                    '--t-end', '0.05', '--out', '@t.csv']
        elif kind == 'coverage':
            files = {'r.csv': mutate(rng, head(recording, 120)), 'r.meta.json': meta,
                     'p.json': mutate(rng, box) if rng.random() < 0.5 else point}
            args = ['coverage', '--params', '@p.json', '@r.csv', '--max-pieces', '2',
                    '--max-seconds', '3'] + rng.choice(
                        [[], ['--horizon', '0.05'], ['--y0', '0,0,-1.7457:-1.7449,0']])
        elif kind == 'resume':
            files = {'r.csv': head(recording, 120), 'r.meta.json': meta, 'p.json': box,
                     'ck.json': None}  # written by the first run below
            args = ['coverage', '--params', '@p.json', '@r.csv', '--y0', '0,0,-1.7457:-1.7449,0',
                    '--max-pieces', '3', '--resume', '@ck.json']
        else:
            v = lambda: rng.choice(VALUES)
            args = rng.choice([
                ['simulate', '--params', '@p.json', '--y0', rng.choice(Y0), '--t-end',
                 rng.choice(['0.05', v()]), '--out', '@t.csv'] + rng.choice(
                     [[], ['--tau', v()], ['--tau', '-0.01:0.01', '--control-step', v()],
                      ['--order', v()], ['--max-step', v()], ['--rel-tol', v()],
                      ['--times', v()], ['--remainder-symbols', v()], ['--min-order', v()],
                      ['--tau', '0:0.01', '--input-varies', '--variation-interval', v()]]),
                ['coverage', '--params', '@p.json', '@r.csv', '--max-pieces', '2',
                 '--max-seconds', '3'] + rng.choice(
                     [['--horizon', v()], ['--horizon', '0.05', '--restart-every', v()],
                      ['--horizon', '0.05', '--horizon-pieces', v()], ['--y0', rng.choice(Y0)],
                      ['--model-error', rng.choice([v(), '0.001,' + v(), '1,2,3'])],
                      ['--encoder-cpr', v()], ['--max-pieces', v()]]),
                ['control', '--params', '@p.json', '--y0', rng.choice(Y0), '--t-end',
                 rng.choice(['0.03', v()]), '--out', '@run'] + rng.choice(
                     [[], ['--time-budget', v()], ['--tc', v()], ['--encoder-cpr', v()],
                      ['--input-limit', v()], ['--voltage-limit', v()], ['--tol', v()],
                      ['--voltage-limit', '10', '--motor', rng.choice([v(), v() + ',' + v(),
                                                                       '0.042,' + v() + ',8.4'])],
                      ['--input-limit', v(), '--voltage-limit', v()],
                      ['--actuator', rng.choice(['voltage', 'torque', v()])],
                      ['--actuator', 'voltage', '--voltage-limit', v()],
                      ['--fallback', rng.choice(['tail', 'baseline', v()])]]),
                ['filter', '@r.csv', '--out', '@o.csv'] + rng.choice(
                    [['--order', v()], ['--cutoff', v()], ['--numtaps', v()], ['--pass', v()],
                     ['--encoder-cpr', v()], ['--kt', v()], ['--km', v()]]),
                ['generate', '--scenario', rng.choice(['a', 'zz']), '--seed', v(), '--out',
                 '@g.csv'] + rng.choice([[], ['--fs', v()]]),
                ['dsp', 'differentiator', '--numtaps', v(), '--fs', v(), '--pass', v(), '--stop',
                 v()],
                ['identify', '@w.csv', '--out', '@id', '--method', 'idm', '--max-seconds', '1',
                 '--integral-windows', '0.2', '--held-acceleration',
                 rng.choice([v(), v() + ',' + v(), 'auto', 'off'])],
                ['identify', '@w.csv', '--out', '@id', '--method', 'idm', '--max-seconds', '1',
                 '--integral-windows', '0.2', '--arm-spring', v()]])
            files = {'p.json': point, 'r.csv': head(recording, 200), 'r.meta.json': meta,
                     'w.csv': noise, 'w.meta.json': noise_meta}
        return kind, files, args

    def run(folder, args):
        cmd = [a.vnmpc, '-q'] + [x.replace('@', folder + '/') for x in args]
        try:
            p = subprocess.run(cmd, capture_output=True, timeout=300, cwd=folder)
        except subprocess.TimeoutExpired:
            return 'timeout', ''
        return p.returncode, p.stderr.decode('utf-8', 'replace')

    failed = 0
    seen = {}  # (kind, status) -> cases: what the draws exercised
    for n in range(a.cases):
        kind, files, args = case()
        folder = os.path.join(work, 'case')
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
        for name, text in files.items():
            if text is not None:
                with open(os.path.join(folder, name), 'w', encoding='utf-8',
                          errors='surrogateescape') as f:
                    f.write(text)
        if kind == 'resume':
            run(folder, args[:-4] + ['--max-pieces', '2', '--checkpoint', '@ck.json'])
            path = os.path.join(folder, 'ck.json')
            text = open(path).read() if os.path.exists(path) else '{}'
            with open(path, 'w', encoding='utf-8', errors='surrogateescape') as f:
                f.write(mutate(rng, text))
        given = set(os.listdir(folder))
        status, err = run(folder, args)
        lines = [l for l in err.strip().split('\n') if l]
        written = sorted(set(os.listdir(folder)) - given)
        seen[(kind, status)] = seen.get((kind, status), 0) + 1
        why = None
        if status not in (0, 1, 2):
            why = f'status {status}'
        elif any(t in err for t in LIBRARY_TEXT):
            why = 'a library message or a crash'
        elif status == 2 and len(lines) != 1:
            why = f'{len(lines)} lines of error for bad input'
        elif status == 2 and written:
            why = f'bad input, yet it wrote {", ".join(written)}'
        if why:
            failed += 1
            dest = os.path.join(keep, f'case{n}')
            shutil.rmtree(dest, ignore_errors=True)
            shutil.copytree(folder, dest)
            with open(os.path.join(dest, 'command'), 'w') as f:
                f.write(' '.join(args) + f'\nstatus {status}\n{err}')
            print(f'FAIL case {n} ({kind}): {why}: {" ".join(args)}\n    {err[:300]!r}')
    print('cases by kind and status: ' + ', '.join(
        f'{k} {st}: {c}' for (k, st), c in sorted(seen.items(), key=lambda x: str(x[0]))))
    print(f'cli fuzz: {a.cases - failed} passed, {failed} failed (seed {a.seed}; failing cases '
          f'kept in {keep})' if failed else f'cli fuzz: {a.cases} passed, 0 failed (seed {a.seed})')
    if not failed:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
