#!/usr/bin/python3
"""Prints the side-by-side table of bench/run.sh and fits the growth exponents."""
import json
import math
import sys

rows = [json.loads(line) for line in open(sys.argv[1])]
print("| N | load | mechanics | control | IR+CSE | print | pfgen total | SymPy | ratio | feedback ops | SymPy ops | ops ratio | feedback ns | SymPy ns | ns ratio | peak MiB |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    g, s = r["pfgen"], r["sympy"]
    print(f"| {r['n']} | {g['load']:.4f} | {g['mechanics']:.4f} | {g['control']:.4f} | {g['lowering']:.4f} | "
          f"{g['printing']:.4f} | {g['total']:.4f} | {s['seconds']:.2f} | {s['seconds'] / g['total']:.0f}x | "
          f"{r['feedback_ops']} | {s['ops']} | {r['feedback_ops'] / s['ops']:.2f} | {r['feedback_ns']:.0f} | "
          f"{r['sympy_ns']:.0f} | {r['feedback_ns'] / r['sympy_ns']:.2f} | {r['peak_kib'] / 1024:.0f} |")


def exponent(key):
    pts = [(math.log(r["n"]), math.log(key(r))) for r in rows if r["n"] >= 4]
    if len(pts) < 2:
        return float("nan")
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)


print()
print(f"growth (least-squares fit of log time against log N, N >= 4): pfgen N^{exponent(lambda r: r['pfgen']['total']):.2f}, "
      f"SymPy N^{exponent(lambda r: r['sympy']['seconds']):.2f}, feedback ops N^{exponent(lambda r: r['feedback_ops']):.2f} "
      f"(SymPy's N^{exponent(lambda r: r['sympy']['ops']):.2f}), feedback ns N^{exponent(lambda r: r['feedback_ns']):.2f}")

names = list(rows[0].get("functions", {}))
if names:
    print()
    print("ns per call of each emitted function (same harness):")
    print()
    print("| N | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for r in rows:
        print(f"| {r['n']} | " + " | ".join(f"{r['functions'][k]:.0f}" for k in names) + " |")
