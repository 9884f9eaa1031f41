#!/usr/bin/env python3
"""Prints functions longer than a limit (default 120 lines) in the given C++ files: a
function starts where a line ending in ') {' (or 'const {', 'noexcept {') opens a block
outside any other function, and ends at its closing brace."""
import re, sys
limit = 120
files = sys.argv[1:]
if files and files[0].startswith('--limit='):
    limit = int(files[0].split('=')[1]); files = files[1:]
start_re = re.compile(r'^\s*[\w:<>,&*~ ]+\([^;]*\)\s*(const\s*)?(noexcept\s*)?(override\s*)?(->\s*[\w:<>]+\s*)?\{\s*$')
control = re.compile(r'^\s*(if|for|while|switch|else|do|catch|try)\b')
found = 0
for f in files:
    depth, start, name, in_function = 0, 0, '', False
    pending = ''
    for n, line in enumerate(open(f, encoding='utf-8', errors='replace'), 1):
        code = re.sub(r'//.*', '', re.sub(r'"(\\.|[^"\\])*"', '""', line))
        if not in_function:
            joined = (pending + ' ' + code.strip()) if pending else code
            if start_re.match(joined) and not control.match(joined) and 'namespace' not in joined:
                in_function, start, name, fdepth = True, n, joined.strip()[:80], depth
            pending = joined.strip() if joined.rstrip().endswith(',') or joined.rstrip().endswith('(') else ''
        depth += code.count('{') - code.count('}')
        if in_function and depth <= fdepth:
            length = n - start + 1
            if length > limit:
                print(f'{length:5d} {f}:{start} {name}'); found += 1
            in_function = False
sys.exit(1 if found else 0)
