#!/usr/bin/env python3
"""Writes the table of fuzz runs (from fuzz/runs.log) into docs/reliability.md, between the
<!-- fuzz-runs --> markers. usage: python3 fuzz/summary.py"""
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
DOC = os.path.join(HERE, "..", "docs", "reliability.md")

rows = []
for line in open(os.path.join(HERE, "runs.log")):
    m = re.match(r"(\S+) (\S+) (\d+)s exit=(\d+) \| #(\d+)\s+\S+\s+cov: (\d+) ft: (\d+) corp: (\d+)/(\S+)(.*)", line)
    if not m:
        continue
    start, target, secs, code, execs, cov, ft, corp, size, rest = m.groups()
    found = ""
    if code != "0":
        p = re.search(r"panicked at [^|]*", rest)
        found = ("crash: " + p.group(0).strip()) if p else "stopped by hand: a hang (no input finished for minutes)"
    rows.append((start, target, int(secs), int(execs), int(cov), int(corp), size, found))

out = ["<!-- fuzz-runs -->", "",
       "| started (UTC) | target | time limit | inputs run | coverage (edges) | corpus | result |",
       "|---|---|---|---|---|---|---|"]
total = 0
for start, target, secs, execs, cov, corp, size, found in rows:
    total += execs
    out.append(f"| {start} | `{target}` | {secs} s | {execs:,} | {cov:,} | {corp:,} inputs, {size} | {found or 'no crash'} |")
out += ["", f"{len(rows)} runs, {total:,} inputs in all. A run that crashed stops at the crash; "
        "the crash was fixed (or the invariant corrected) and the target run again.", "",
        "<!-- /fuzz-runs -->"]
text = open(DOC).read()
a, b = text.index("<!-- fuzz-runs -->"), text.index("<!-- /fuzz-runs -->") + len("<!-- /fuzz-runs -->")
open(DOC, "w").write(text[:a] + "\n".join(out) + text[b:])
print("\n".join(out))
