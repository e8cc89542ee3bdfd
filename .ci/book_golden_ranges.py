#!/usr/bin/env python3
"""Points the book's `{{#include …model_errors.txt:A:B}}` line ranges at their messages again
after the golden file changed (each include is followed by a `<!-- golden: NAME -->` marker
naming its case). tests/it/book.rs fails until the ranges are right; this script makes them so."""
import re
import sys
from pathlib import Path

root = Path(__file__).resolve().parent.parent
golden = (root / "phs-model/tests/golden/model_errors.txt").read_text().split("\n")
ranges = {}
i = 0
while i < len(golden):
    m = re.match(r"=== (\S+)", golden[i])
    if m:
        j = i + 1
        while j < len(golden) and golden[j].strip() != "":
            j += 1
        ranges[m.group(1)] = (i + 2, j)
        i = j
    i += 1
changed = 0
for md in (root / "book/src").rglob("*.md"):
    text = md.read_text()

    def fix(m):
        name = m.group(2)
        if name not in ranges:
            sys.exit(f"{md}: golden case '{name}' is not in the golden file")
        a, b = ranges[name]
        return re.sub(r"model_errors\.txt:\d+:\d+", f"model_errors.txt:{a}:{b}", m.group(0))

    new = re.sub(
        r"\{\{#include [./]*phs-model/tests/golden/model_errors\.txt:\d+:\d+\}\}(\n[^\n]*){0,3}?\n<!-- golden: (\S+) -->",
        fix,
        text,
    )
    if new != text:
        md.write_text(new)
        changed += 1
print(f"{changed} chapter(s) updated")
