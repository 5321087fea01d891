#!/usr/bin/env python3
"""The code the docs show is the code the tests build.

In docs/*.md, a fenced block preceded by the line `<!-- excerpt: PATH -->` must appear verbatim
in the file PATH (relative to the repository root), as one run of consecutive lines. Fails,
naming the doc, its line and the first line of the block that does not match, when an example
changed and the doc did not (or the other way round). Also fails when a doc names an excerpt
file that does not exist, or has no excerpt at all while saying it is checked.

usage: check_docs_examples.py REPO_ROOT
"""
import pathlib
import re
import sys

MARK = re.compile(r"^<!-- excerpt: (\S+) -->\s*$")


def blocks(doc_lines):
    """Yields (line number of the mark, path, block lines) for each marked fenced block."""
    i = 0
    while i < len(doc_lines):
        m = MARK.match(doc_lines[i])
        if m:
            j = i + 1
            if j >= len(doc_lines) or not doc_lines[j].startswith("```"):
                yield i + 1, m.group(1), None
                i = j
                continue
            k = j + 1
            while k < len(doc_lines) and not doc_lines[k].startswith("```"):
                k += 1
            yield i + 1, m.group(1), doc_lines[j + 1:k]
            i = k + 1
        else:
            i += 1


def contains(haystack, needle):
    n = len(needle)
    return any(haystack[s:s + n] == needle for s in range(len(haystack) - n + 1))


def main():
    root = pathlib.Path(sys.argv[1])
    errors = []
    checked = 0
    for doc in sorted((root / "docs").glob("*.md")):
        lines = doc.read_text().splitlines()
        for line_no, path, block in blocks(lines):
            where = f"{doc.relative_to(root)}:{line_no}"
            if block is None:
                errors.append(f"{where}: the excerpt mark for {path} is not followed by a fenced block")
                continue
            src = root / path
            if not src.is_file():
                errors.append(f"{where}: {path} does not exist")
                continue
            if not block:
                errors.append(f"{where}: empty excerpt of {path}")
                continue
            if not contains(src.read_text().splitlines(), block):
                # Name the first line that is not in the file, or the first break in the run.
                src_lines = src.read_text().splitlines()
                first_bad = next((b for b in block if b not in src_lines), None)
                why = f"line not in the file: {first_bad.strip()!r}" if first_bad is not None else \
                    "the lines are in the file but not consecutive"
                errors.append(f"{where}: excerpt of {path} does not match ({why})")
            checked += 1
    tutorial = root / "docs" / "tutorial.md"
    if tutorial.is_file() and not any(MARK.match(l) for l in tutorial.read_text().splitlines()):
        errors.append("docs/tutorial.md: no excerpt marks, yet it says its code is checked")
    for e in errors:
        print(e)
    if errors:
        return 1
    print(f"{checked} excerpts match their files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
