#!/usr/bin/env python3
"""One unit convention (docs/architecture.md, "Units, special values and numbers"): pi, the degree
factors, NaN and infinity are defined once, in include/vservo/core/units.hpp (kPi, kTwoPi,
kRadPerDeg, kDegPerRad, kNaN, kInf). Fails, naming file:line, when a C++ source or header under
src/, app/, include/, python/src/, bench/, tools/ or tests/ defines or spells its own:
  1. a constant named like one of them (constexpr double kDeg, kRadToDeg, kNaN, kPi...);
  2. a degree conversion written out (180 / pi, pi / 180, with any spelling of pi);
  3. pi, NaN or infinity spelled inline (std::numbers::pi, M_PI, 3.14159..., quiet_NaN(),
     std::nan(""), NAN, numeric_limits<double>::infinity(), INFINITY);
  4. a local constant for one of them (constexpr double pi = ..., deg = ..., nan = ...).
Comments and string literals are not read. Exit status 1 with one line per finding."""
import pathlib
import re
import sys

DIRS = ["src", "app", "include", "python/src", "bench", "tools", "tests"]
EXTS = {".cpp", ".hpp", ".h", ".cc", ".cxx"}
UNITS_HEADER = pathlib.PurePosixPath("include/vservo/core/units.hpp")

PI = r"(?:\bk?[Pp]i\b|\bM_PI\b|std::numbers::pi\b|\b3\.14159\d*)"
RULES = [
    (re.compile(r"\bconstexpr\s+(?:const\s+)?double\s+k(?:Deg|RadToDeg|DegToRad|Rad|NaN|Nan|Pi|TwoPi|Inf)\b"),
     "defines its own unit constant"),
    (re.compile(r"\b180(?:\.0*)?\s*/\s*\(?\s*" + PI + "|" + PI + r"\s*/\s*180(?:\.0*)?\b"),
     "writes out a degree conversion"),
    (re.compile(r"std::numbers::pi\b|\bM_PI\b|\b3\.14159\d*"), "spells pi"),
    (re.compile(r"quiet_NaN\s*\(|signaling_NaN\s*\(|\bstd::nanf?\s*\(|\bNAN\b"), "spells NaN"),
    (re.compile(r"numeric_limits<\s*double\s*>::infinity\s*\(|\bINFINITY\b|\bHUGE_VAL\b"), "spells infinity"),
    (re.compile(r"\bconstexpr\s+(?:const\s+)?double\s+(?:pi|two_pi|deg|rad|deg2rad|rad2deg|nan|inf)\s*="),
     "defines a local unit constant"),
]
HINT = "use kPi, kTwoPi, kRadPerDeg, kDegPerRad, kNaN or kInf (vservo/core/units.hpp)"


def code_only(text):
    """The text with comments and string/char literals blanked, line breaks kept."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif c == 'R' and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            k = text.find("(", i + 2)
            delim = ")" + text[i + 2:k] + '"'
            j = text.find(delim, k)
            j = n if j < 0 else j + len(delim)
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    findings, count = [], 0
    for d in DIRS:
        for f in sorted((root / d).rglob("*")):
            if f.suffix not in EXTS or not f.is_file():
                continue
            rel = pathlib.PurePosixPath(f.relative_to(root).as_posix())
            if rel == UNITS_HEADER:
                continue
            count += 1
            for n, line in enumerate(code_only(f.read_text(errors="replace")).splitlines(), 1):
                for rx, what in RULES:
                    if rx.search(line):
                        findings.append(f"{rel}:{n}: {what}: {line.strip()}")
                        break
    for x in findings:
        print(x)
    print(f"check_units: {count} files, {len(findings)} findings" + (f" ({HINT})" if findings else ""))
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
