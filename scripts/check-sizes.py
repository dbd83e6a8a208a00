#!/usr/bin/env python3
"""Checks the library's and the tools' sizes: no function over 80 lines and no source file over
800 lines in include/, src/ and Modules/ (tests and fixtures aside), so that each fits in a
reader's head. Functions are found by Universal Ctags (their first and last line)."""
import json
import pathlib
import subprocess
import sys

MAX_FUNCTION_LINES = 80
MAX_FILE_LINES = 800
ROOTS = ["include", "src", "Modules"]
SUFFIXES = {".h", ".hxx", ".cxx"}


def sources(top):
    listed = subprocess.run(["git", "ls-files", *ROOTS], cwd=top, check=True, capture_output=True, text=True)
    for name in listed.stdout.split():
        path = pathlib.PurePosixPath(name)
        if path.suffix in SUFFIXES and "Testing" not in path.parts:
            yield name


def functions(top, files):
    tags = subprocess.run(["ctags", "--output-format=json", "--fields=+ne", "--kinds-C++=f", "--language-force=C++",
                           "-f", "-", *files], cwd=top, check=True, capture_output=True, text=True)
    for line in tags.stdout.splitlines():
        tag = json.loads(line)
        if tag.get("_type") == "tag" and tag.get("kind") == "function" and "end" in tag:
            scope = [part for part in tag.get("scope", "").split("::") if part and not part.startswith("__anon")]
            yield tag["path"], tag["line"], tag["end"] - tag["line"] + 1, "::".join(scope + [tag["name"]])


def main():
    top = pathlib.Path(__file__).resolve().parent.parent
    files = sorted(sources(top))
    faults = []
    for name in files:
        lines = (top / name).read_text(encoding="utf-8").count("\n")
        if lines > MAX_FILE_LINES:
            faults.append(f"{name}: {lines} lines (at most {MAX_FILE_LINES}): split it by what its parts do")
    for path, line, length, name in functions(top, files):
        if length > MAX_FUNCTION_LINES:
            faults.append(f"{path}:{line}: {name} is {length} lines (at most {MAX_FUNCTION_LINES})")
    for fault in faults:
        print("sizes: " + fault, file=sys.stderr)
    if faults:
        return 1
    print(f"sizes: {len(files)} files, none over {MAX_FILE_LINES} lines, no function over {MAX_FUNCTION_LINES}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
