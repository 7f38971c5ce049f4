#!/bin/bash
# Per-instruction profile of the sample pass's JIT code on lavapipe: callgrind
# counts laid onto a disassembly of the code llvmpipe generated, plus a
# summary of the hot loops (cost per iteration, top opcodes).
# usage: benches/annotate_jit.sh OUT_PREFIX [cornell|ml|SCENE.gltf] [power|balance|optimal]
#   TECHNIQUES (default: the scene's default set): as omis render --techniques
#   writes OUT_PREFIX.asm (count, address, instruction per line) and prints the loops
# needs: valgrind, gdb (vgdb), binutils objdump, python3,
#        cargo build --release --example perf_probe
# The dump must come from inside valgrind: natively LLVM emits other code.
set -euo pipefail
cd "$(dirname "$0")/.."
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/omis-xdg-$(id -u)} LP_NUM_THREADS=0 OMIS_PROBE_PAUSE=40
mkdir -p -m 0700 "$XDG_RUNTIME_DIR"
P=$1; S=${2:-cornell}; M=${3:-power}
B=$(mktemp); cp target/release/examples/perf_probe "$B"; chmod +x "$B"
"$B" 16 1 "$S" "$M" ${TECHNIQUES:-} >/dev/null 2>&1   # fills Mesa's shader cache: no JIT counted
rm -f "$P".cg*
valgrind --tool=callgrind --dump-instr=yes --vgdb=yes --smc-check=all --callgrind-out-file="$P.cg" "$B" 64 8 "$S" "$M" ${TECHNIQUES:-} > "$P.vg.log" 2>&1 &
VP=$!
for _ in $(seq 1 300); do sleep 1; grep -q "mean" "$P.vg.log" && break; done
sleep 1
callgrind_control -d "$VP" >/dev/null   # counts so far, while the JIT code is alive
sleep 2
CG="$P.cg.1"; [ -f "$CG" ] || CG="$P.cg"   # the dump made while the JIT code is alive
# The hottest function (the JIT kernel) and its address range.
read -r LO HI < <(python3 - "$CG" "$P.counts" <<'PY'
import collections, sys, json
cur = None; costs = collections.defaultdict(collections.Counter); last = 0; in_calls = False
obs = {}; jit = False   # JIT code has no object file: callgrind's "???"
for l in open(sys.argv[1]):
    if l.startswith(('ob=', 'cob=')):   # an object's name comes with its first id, either kind
        k, _, name = l.split('=', 1)[1].strip().partition(' ')
        if name: obs[k] = name
        if l[0] == 'o': jit = obs.get(k, k) == '???'
        continue
    if l.startswith('fn='): cur = l.split()[0] if jit else None; continue
    if l.startswith('calls='): in_calls = True; continue
    if l and l[0] in '0123456789+-*':
        p = l.split(); a = p[0]
        try:
            addr = int(a, 16) if a.startswith('0x') else last + int(a[1:]) if a[0] == '+' else last - int(a[1:]) if a[0] == '-' else last if a == '*' else int(a)
        except ValueError: continue
        last = addr
        if in_calls: in_calls = False; continue
        if len(p) > 1: costs[cur][addr] += int(p[-1])
costs.pop(None, None)
f = max(costs, key=lambda k: sum(costs[k].values())); c = costs[f]
json.dump({str(k): v for k, v in c.items()}, open(sys.argv[2], 'w'))
print(hex((min(c) >> 12) << 12), hex(((max(c) >> 12) + 1) << 12))
PY
)
gdb -batch -ex "target remote | vgdb --pid=$VP" -ex "dump binary memory $P.bin $LO $HI" -ex detach > "$P.gdb.log" 2>&1 || true
wait "$VP" || true
objdump -D -b binary -m i386:x86-64 --adjust-vma="$LO" "$P.bin" > "$P.objdump"
python3 - "$P" <<'PY'
import collections, json, re, sys
P = sys.argv[1]
c = {int(k): v for k, v in json.load(open(P + '.counts')).items()}
rows = []
for l in open(P + '.objdump'):
    m = re.match(r'\s*([0-9a-f]+):\t[^\t]*\t?(.*)', l.rstrip())
    if m: rows.append((int(m.group(1), 16), c.get(int(m.group(1), 16), 0), m.group(2)))
open(P + '.asm', 'w').write('\n'.join('%10d %x: %s' % (n, a, t) for a, n, t in rows))
tot = sum(n for _, n, _ in rows)
print('total %d instructions in the kernel' % tot)
for i, (a, n, t) in enumerate(rows):
    m = re.match(r'j\w+\s+0x([0-9a-f]+)', t)
    if not m or n < tot / 10000: continue
    tgt = int(m.group(1), 16)
    if tgt >= a: continue
    body = [(n2, t2) for a2, n2, t2 in rows if tgt <= a2 <= a]
    s = sum(n2 for n2, _ in body)
    if s < tot / 50: continue
    ops = collections.Counter()
    for n2, t2 in body:
        if t2.split(): ops[t2.split()[0]] += n2
    print('loop %x-%x: %.1f %% of all, %d iterations, %d instructions per iteration (8 lanes)' % (tgt, a, 100 * s / tot, n, s // max(n, 1)))
    print('   ' + ' '.join('%s:%.0f' % (o, k / n) for o, k in ops.most_common(12)))
PY
