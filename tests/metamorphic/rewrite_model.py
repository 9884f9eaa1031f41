#!/usr/bin/env python3
"""Writes a rewrite of a pfgen model file that means the same system (issue 30).

    rewrite_model.py VARIANT IN.toml OUT.toml

VARIANT is one of
  derived   every numeric parameter after the first nonzero one becomes an expression of it
            with the same value ("(0.8/1.0)*m1"), so the model has derived parameters;
  renamed   every parameter, coordinate, velocity, input and curve parameter gets a prefix;
  reordered the terms of every sum at the top of K, V, R, the equations, the forces, h and s
            are written in reverse order, and "+ 0*P" (P the first parameter) is added;
  all       the three at once.
The model's `name` gets "_VARIANT" appended (the emitted namespace), relative file names
(URDF, waypoint CSV) become absolute, and comments are lost. The test that compiles the
emitted code of both files and compares every function is tests/metamorphic_test.cpp.
"""
import json
import math
import os
import re
import sys
import tomllib

PREFIX = "mm_"
TOKEN = re.compile(r"(?P<number>(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<other>.)",
                   re.S)
# Tables whose strings are expressions (or names used in expressions).
EXPRESSION_TABLES = ("parameters", "lagrangian", "equations", "inputs", "coordinates", "output", "path",
                     "check", "sketch")
# Strings that are sums worth reordering.
SUMS = {("lagrangian", "kinetic"), ("lagrangian", "potential"), ("lagrangian", "dissipation"),
        ("equations", "mass"), ("equations", "coriolis"), ("equations", "gravity"), ("equations", "damping"),
        ("inputs", "forces"), ("output", "y"), ("path", "constraint")}


def rename_text(text, names):
    out = []
    for m in TOKEN.finditer(text):
        if m.group("name") and m.group("name") in names:
            out.append(names[m.group("name")])
        else:
            out.append(m.group(0))
    return "".join(out)


def top_level_terms(text):
    """[(sign, term)] of the sum at the top of text; None when it has no top-level sign."""
    terms, depth, start, sign = [], 0, 0, "+"
    previous = ""  # the last non-space character before i
    i = 0
    while i < len(text):
        c = text[i]
        if c in "([":
            depth += 1
        elif c in ")]":
            depth -= 1
        elif c in "+-" and depth == 0 and previous and (previous.isalnum() or previous in "_).") \
                and not exponent_sign(text, i):
            terms.append((sign, text[start:i]))
            sign, start = c, i + 1
        if not c.isspace():
            previous = c
        i += 1
    terms.append((sign, text[start:]))
    return terms


def exponent_sign(text, i):
    """Whether the sign at i is a number's exponent sign (1e-5, 2.5E+3)."""
    j = i - 1
    while j >= 0 and text[j].isspace():
        j -= 1
    if j < 1 or text[j] not in "eE":
        return False
    k = j - 1
    while k >= 0 and (text[k].isdigit() or text[k] == "."):
        k -= 1
    return k < j - 1 and (k < 0 or not (text[k].isalnum() or text[k] == "_"))


def reordered(text, zero):
    terms = top_level_terms(text)
    parts = []
    for n, (sign, term) in enumerate(reversed(terms)):
        term = "(" + term.strip() + ")"
        if n == 0:
            parts.append(("-" if sign == "-" else "") + term)
        else:
            parts.append(f" {sign} {term}")
    return "".join(parts) + " + " + zero


def map_strings(value, f):
    if isinstance(value, str):
        return f(value)
    if isinstance(value, list):
        return [map_strings(v, f) for v in value]
    if isinstance(value, dict):
        return {k: map_strings(v, f) for k, v in value.items()}
    return value


def derive_parameters(model):
    params = model.get("parameters", {})
    numeric = [(k, v) for k, v in params.items()
               if isinstance(v, (int, float)) and not isinstance(v, bool)]
    base = next(((k, v) for k, v in numeric if v != 0 and math.isfinite(v)), None)
    if base is None:
        return
    base_name, base_value = base
    seen_base = False
    for k, v in numeric:
        if k == base_name:
            seen_base = True
            continue
        if not seen_base:
            continue  # an expression may only use earlier parameters
        params[k] = f"{repr(float(v) / float(base_value))}*{base_name}"


def rename(model):
    names = {}
    for k in model.get("parameters", {}):
        names[k] = PREFIX + k
    coords = model.get("coordinates", {})
    if "q" in coords:
        dq = coords.get("dq", ["d" + q for q in coords["q"]])
        for q, v in zip(coords["q"], dq):
            names[q] = PREFIX + q
            names[v] = PREFIX + v
        coords["dq"] = dq
    for u in model.get("inputs", {}).get("u", []):
        names[u] = PREFIX + u
    path = model.get("path", {})
    if "curve" in path:
        parameter = path.get("parameter", "theta")
        if isinstance(parameter, list):
            for p in parameter:
                names[p] = PREFIX + p
        else:
            names[parameter] = PREFIX + parameter
            path["parameter"] = parameter
    if "parameters" in model:
        model["parameters"] = {names[k]: v for k, v in model["parameters"].items()}
    for table in EXPRESSION_TABLES:
        if table in model:
            model[table] = {key: (map_strings(v, lambda s: rename_text(s, names))
                                  if not (table == "path" and key == "waypoints") else v)
                            for key, v in model[table].items()}


def reorder(model):
    params = list(model.get("parameters", {}))
    zero = f"0*{params[0]}" if params else "0"
    for (table, key) in SUMS:
        if table in model and key in model[table]:
            model[table][key] = map_strings(model[table][key], lambda s: reordered(s, zero))


def absolute_files(model, folder):
    robot = model.get("robot", {})
    if isinstance(robot.get("urdf"), str) and not os.path.isabs(robot["urdf"]):
        robot["urdf"] = os.path.normpath(os.path.join(folder, robot["urdf"]))
    path = model.get("path", {})
    if isinstance(path.get("waypoints"), str) and not os.path.isabs(path["waypoints"]):
        path["waypoints"] = os.path.normpath(os.path.join(folder, path["waypoints"]))


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise ValueError(f"cannot write {v!r}")


def toml_text(model, prefix=""):
    lines, tables = [], []
    for k, v in model.items():
        (tables if isinstance(v, dict) else lines).append((k, v))
    text = "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in lines)
    for k, v in tables:
        name = prefix + json.dumps(k)
        text += f"\n[{name}]\n" + toml_text(v, name + ".")
    return text


def main():
    variant, source, target = sys.argv[1:4]
    with open(source, "rb") as f:
        model = tomllib.load(f)
    absolute_files(model, os.path.dirname(os.path.abspath(source)))
    if variant in ("derived", "all"):
        derive_parameters(model)
    if variant in ("reordered", "all"):
        reorder(model)
    if variant in ("renamed", "all"):
        rename(model)
    if variant not in ("derived", "renamed", "reordered", "all"):
        sys.exit(f"rewrite_model.py: unknown variant {variant}")
    model["name"] = f"{model['name']}_{variant}"
    with open(target + ".tmp", "w") as f:
        f.write(toml_text(model))
    os.replace(target + ".tmp", target)


if __name__ == "__main__":
    main()
