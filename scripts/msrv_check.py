#!/usr/bin/env python3
"""Checks that Cargo.toml's rust-version is not below what the code and its dependencies need.

Only one toolchain is at hand, so nothing is built with the declared one; instead three things
that each say which Rust they need are compared with `rust-version`:

- the standard library: clippy's `incompatible_msrv` lint reads `rust-version` and refuses
  any item stabilised after it (CI runs it; this script does not);
- the language: the features stabilised after Rust 1.85 (the first with edition 2024, which
  cargo itself enforces) that can be recognised in the source text, in LANGUAGE below; add a
  row when the code first uses a newer one;
- the dependencies: each package of Cargo.lock's resolution that declares a rust-version
  (from `cargo metadata`).

It also checks that the README names the same version. Prints what needs what, and exits 1
if the declared version is lower than any of it (or the README disagrees).

Usage: python3 scripts/msrv_check.py [--declared VERSION]   (from anywhere in the repository)
  --declared VERSION  check against VERSION instead of Cargo.toml's (to see the check fail)
"""

import json
import pathlib
import re
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent

# Target features the `#[target_feature(enable = ...)]` attribute accepts only from a version
# on (x86 ones after 1.85; everything older is below the edition's 1.85 anyway).
TARGET_FEATURES = [
    ((1, 89), re.compile(r"avx512\w*|sha512|sm3|sm4|kl|widekl")),
]

# (version, what, pattern over a file's text with comments blanked out).
LANGUAGE = [
    (
        (1, 86),
        "#[target_feature] on a safe function",
        re.compile(
            r"#\[target_feature\([^\]]*\)\]\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?fn\b"
        ),
    ),
    ((1, 88), "let chains (`&& let`)", re.compile(r"&&\s*let\s")),
    ((1, 88), "let chains (`if let … &&`)", re.compile(r"\b(?:if|while)\s+let\b[^{;\n]*&&")),
    ((1, 88), "cfg(true) / cfg(false)", re.compile(r"\bcfg\s*\(\s*(?:true|false)\s*\)")),
    ((1, 88), "naked functions", re.compile(r"#\[unsafe\(naked\)\]")),
    ((1, 89), "an inferred array length (`[x; _]`)", re.compile(r";\s*_\s*\]")),
]


def version(text):
    parts = [int(p) for p in text.split(".")]
    return tuple((parts + [0, 0])[:2])


def shown(v):
    return f"{v[0]}.{v[1]}"


def code_text(path):
    """The file's text with comments and string contents blanked (so lines keep their numbers)."""
    text = path.read_text()
    out = []
    i, n = 0, len(text)
    while i < n:
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith("'\"'", i):  # the character '"'
            out.append("' '")
            i += 3
        elif (raw := re.match(r'r(#*)"', text[i : i + 260])) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            close = '"' + raw.group(1)
            j = text.find(close, i + len(raw.group(0)))
            j = n if j < 0 else j
            out.append(raw.group(0) + re.sub(r"[^\n]", " ", text[i + len(raw.group(0)) : j]) + close)
            i = j + len(close)
        elif text[i] == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('"' + re.sub(r"[^\n]", " ", text[i + 1 : j]) + '"')
            i = j + 1
        else:
            out.append(text[i])
            i += 1
    return "".join(out)


def language_needs():
    """(version, where, what) for every recognised feature in the crate's Rust files."""
    needs = []
    for folder in ("src", "tests", "benches", "examples"):
        for path in sorted((ROOT / folder).rglob("*.rs")):
            raw = path.read_text()
            code = code_text(path)
            rel = path.relative_to(ROOT)
            line_of = lambda pos: code.count("\n", 0, pos) + 1
            for v, what, pattern in LANGUAGE:
                for m in pattern.finditer(code):
                    needs.append((v, f"{rel}:{line_of(m.start())}", what))
            # Target features are named in strings, so they are read from the raw text, on
            # lines that are code.
            for m in re.finditer(r"#\[target_feature\(\s*enable\s*=\s*\"([^\"]+)\"", raw):
                if code[m.start()] != "#":
                    continue
                for feature in m.group(1).split(","):
                    for v, names in TARGET_FEATURES:
                        if names.fullmatch(feature.strip()):
                            needs.append((v, f"{rel}:{line_of(m.start())}", f"target feature {feature}"))
    return needs


def dependency_needs():
    """(version, package, 'rust-version') for each resolved package that declares one."""
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--locked"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    meta = json.loads(out)
    resolved = {node["id"] for node in meta["resolve"]["nodes"]}
    root = meta["resolve"]["root"]
    needs = []
    for package in meta["packages"]:
        if package["id"] in resolved and package["id"] != root and package.get("rust_version"):
            needs.append(
                (version(package["rust_version"]), f"{package['name']} {package['version']}", "its rust-version")
            )
    return needs


def main():
    manifest = tomllib.loads((ROOT / "Cargo.toml").read_text())
    declared_text = manifest["package"]["rust-version"]
    if sys.argv[1:2] == ["--declared"] and len(sys.argv) == 3:
        declared_text = sys.argv[2]
    elif len(sys.argv) > 1:
        print(__doc__.split("Usage: ")[1].strip(), file=sys.stderr)
        return 2
    declared = version(declared_text)
    needs = language_needs() + dependency_needs()
    needs.sort(key=lambda n: n[0], reverse=True)
    top = needs[0][0] if needs else (1, 85)
    print(f"rust-version = {declared_text}; the highest need found: Rust {shown(top)}")
    for v, where, what in needs[:8]:
        print(f"  {shown(v)}  {where}: {what}")
    failed = False
    for v, where, what in needs:
        if v > declared:
            print(f"FAIL {where} needs Rust {shown(v)} ({what}), above rust-version {declared_text}")
            failed = True
    readme = (ROOT / "README.md").read_text()
    if f"Rust {declared_text} or newer" not in readme:
        print(f"FAIL the README does not say 'Rust {declared_text} or newer'")
        failed = True
    if failed:
        return 1
    print("ok: nothing found needs a Rust newer than rust-version")
    return 0


if __name__ == "__main__":
    sys.exit(main())
