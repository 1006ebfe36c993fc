#!/usr/bin/env python3
"""Fails when a non-test C++ source is over 600 lines or a function in one is
over 80 lines (the limits in README's "Code size" section).

    scripts/check_size.py [ROOT]        ROOT defaults to the checkout

Function bodies are found by brace matching after comments and string
literals are blanked out: a '{' outside any function whose head ends in ')'
(plus qualifiers) opens a function; lambdas and blocks inside count toward
the enclosing function.
"""
import os
import re
import sys

MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 80
DIRS = ["core", "index", "server", "clients", "bench"]
HEAD_IS_FUNCTION = re.compile(
    r"\)\s*(const|override|noexcept|final|mutable|->\s*[\w:<>,\s*&]+|\s)*$")
HEAD_IS_CONTROL = re.compile(r"^(if|for|while|switch|catch|do|else)\b")
HEAD_IS_TYPE = re.compile(r"\b(namespace|class|struct|enum|union)\b[^()]*$")
FUNCTION_NAME = re.compile(r"([\w:~]+)\s*\(")


def blank_comments_and_strings(src):
    """`src` with comments and literals emptied, newlines kept."""
    out, i, n = [], 0, len(src)
    while i < n:
        if src.startswith("//", i):
            j = src.find("\n", i)
            i = n if j < 0 else j
        elif src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * src.count("\n", i, j))
            i = j
        elif src.startswith('R"', i) and re.match(r'R"([^(\s]*)\(', src[i:]):
            delim = ")" + re.match(r'R"([^(\s]*)\(', src[i:]).group(1) + '"'
            j = src.find(delim, i)
            j = n if j < 0 else j + len(delim)
            out.append('""' + "\n" * src.count("\n", i, j))
            i = j
        elif src[i] in "\"'" and not (src[i] == "'" and i > 0 and src[i - 1].isalnum()):
            quote, j = src[i], i + 1
            while j < n and src[j] != quote and src[j] != "\n":
                j += 2 if src[j] == "\\" else 1
            out.append(quote * 2)
            i = j + 1
        else:
            out.append(src[i])
            i += 1
    return "".join(out)


def long_functions(text):
    """(lines, name, first line) of every function body in `text`."""
    found, stack, line, last_stop = [], [], 1, -1
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        elif c in "{}":
            if c == "{":
                head = text[last_stop + 1:i].strip()
                inside = any(kind == "f" for kind, _, _ in stack)
                is_function = (not inside and HEAD_IS_FUNCTION.search(head)
                               and not HEAD_IS_CONTROL.match(head)
                               and not HEAD_IS_TYPE.search(head))
                names = FUNCTION_NAME.findall(head) if is_function else []
                stack.append(("f" if is_function else "b", line,
                              names[0] if names else ""))
            elif stack:
                kind, start, name = stack.pop()
                if kind == "f":
                    found.append((line - start + 1, name, start))
        if c in ";{}":
            last_stop = i
    return found


def is_test(path):
    return re.search(r"_(test|fuzz)\.cc$|_test_util\.h$", path) is not None


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..")
    problems = []
    for top in DIRS:
        for folder, _, files in os.walk(os.path.join(root, top)):
            for name in sorted(files):
                path = os.path.join(folder, name)
                rel = os.path.relpath(path, root)
                if not name.endswith((".cc", ".h")) or is_test(rel):
                    continue
                with open(path, errors="replace") as f:
                    src = f.read()
                lines = src.count("\n")
                if lines > MAX_FILE_LINES:
                    problems.append("%s: %d lines (max %d)" % (rel, lines, MAX_FILE_LINES))
                for length, fn, start in long_functions(blank_comments_and_strings(src)):
                    if length > MAX_FUNCTION_LINES:
                        problems.append("%s:%d: %s is %d lines (max %d)" % (
                            rel, start, fn, length, MAX_FUNCTION_LINES))
    for p in problems:
        print(p)
    print("check_size: %d problem(s)" % len(problems))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
