#!/usr/bin/python3
"""The SymPy side of the chain benchmark (a benchmark dependency only, never a test one).

Derives from a pfgen model file the ingredients of the path-following controller -- M,
the Christoffel term C(q, dq) dq + G + dR/ddq, grad(lambda), dq' Hess(lambda) dq, grad(pi),
dq' Hess(pi) dq -- runs sympy.cse on all of them jointly and writes C code for them.

usage: sympy_chain.py MODEL.toml OUT.cpp   (prints one JSON line: seconds, ops)
"""
import json
import re
import sys
import time
import tomllib

import sympy as sp


def main(model_path, out_path):
    start = time.perf_counter()
    with open(model_path, "rb") as f:
        model = tomllib.load(f)
    names = list(model.get("parameters", {}))
    q_names = model["coordinates"]["q"]
    dq_names = model["coordinates"].get("dq", ["d" + n for n in q_names])
    n = len(q_names)
    P = [sp.Symbol(f"p_{i}", real=True) for i in range(len(names))]
    Q = [sp.Symbol(f"q_{i}", real=True) for i in range(n)]
    DQ = [sp.Symbol(f"dq_{i}", real=True) for i in range(n)]
    local = {name: s for name, s in zip(names, P)}
    local.update({name: s for name, s in zip(q_names, Q)})
    local.update({name: s for name, s in zip(dq_names, DQ)})
    local["Pi"] = sp.pi

    def parse(text, extra=None):
        env = dict(local)
        env.update(extra or {})
        return sp.sympify(str(text).replace("^", "**"), locals=env)

    lag = model["lagrangian"]
    K = parse(lag["kinetic"])
    V = parse(lag.get("potential", "0"))
    R = parse(lag.get("dissipation", "0"))
    M = sp.Matrix(n, n, lambda i, j: sp.diff(K, DQ[i], DQ[j]))
    dM = [M.diff(x) for x in Q]
    terms = []
    for k in range(n):
        cdq = sum(sp.Rational(1, 2) * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * DQ[i] * DQ[j]
                  for i in range(n) for j in range(n))
        terms.append(cdq + sp.diff(V, Q[k]) + sp.diff(R, DQ[k]))
    y = [parse(e) for e in model["output"]["y"]]
    ys = {f"y{i + 1}": y[i] for i in range(len(y))}
    outputs = [M[i, j] for i in range(n) for j in range(i, n)] + terms
    virtual = [parse(e, ys) for e in model["path"]["constraint"]]
    if "projection" in model["path"]:
        virtual.append(parse(model["path"]["projection"], ys))
    for phi in virtual:
        grad = [sp.diff(phi, x) for x in Q]
        outputs += grad
        outputs.append(sum(sp.diff(grad[i], Q[j]) * DQ[i] * DQ[j] for i in range(n) for j in range(n)))
    replacements, reduced = sp.cse(outputs)
    seconds = time.perf_counter() - start
    ops = sum(sp.count_ops(e) for _, e in replacements) + sum(sp.count_ops(e) for e in reduced)

    def c(e):
        text = sp.ccode(e)
        text = re.sub(r"\bp_(\d+)\b", r"p[\1]", text)
        text = re.sub(r"\bdq_(\d+)\b", r"dq[\1]", text)
        return re.sub(r"\bq_(\d+)\b", r"q[\1]", text)

    lines = ["#include <cmath>", "using namespace std;",
             "void sympy_terms(const double* p, const double* q, const double* dq, double* out) {"]
    for symbol, e in replacements:
        lines.append(f"  const double {symbol} = {c(e)};")
    for i, e in enumerate(reduced):
        lines.append(f"  out[{i}] = {c(e)};")
    lines.append("}")
    lines.append(f"int sympy_outputs() {{ return {len(reduced)}; }}")
    with open(out_path, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(json.dumps({"seconds": seconds, "ops": int(ops), "outputs": len(reduced), "parameters": len(names)}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
