#!/usr/bin/env python3
"""Lists C++ function bodies longer than a limit (default 120 lines).

  scripts/function-lengths.py [--limit N] DIR...

A brace scanner, not a parser: comments, string and raw-string literals are
blanked, then every '{' that follows a parameter list (and is not the body of
an if/for/while/switch/catch or a lambda) opens a function body, whose lines
are counted to its matching '}'. Lambdas count toward the function that holds
them. Exit 1 when any body is longer than the limit (the CONVENTIONS rule that
tests/CMakeLists.txt checks as `function_lengths`), else 0.
"""
import argparse
import os
import re
import sys


def blank_comments_and_strings(src):
    out, i, n = [], 0, len(src)
    keep_newlines = lambda text: re.sub(r'[^\n]', ' ', text)
    while i < n:
        if src.startswith('//', i):
            j = src.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        elif src.startswith('/*', i):
            j = src.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(keep_newlines(src[i:j]))
            i = j
        elif src.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', src[i:])
            end = ')' + (m.group(1) if m else '') + '"'
            j = src.find(end, i)
            j = n if j < 0 else j + len(end)
            out.append(keep_newlines(src[i:j]))
            i = j
        elif src[i] in '"\'':
            q, j = src[i], i + 1
            while j < n and src[j] != q:
                j += 2 if src[j] == '\\' else 1
            out.append(q + keep_newlines(src[i + 1:j]) + q)
            i = j + 1
        else:
            out.append(src[i])
            i += 1
    return ''.join(out)


FUNCTION_TAIL = re.compile(r'\)\s*(const|override|noexcept|final|mutable|->\s*[\w:<>,\s\*&]+|\s)*$')
CONTROL_TAIL = re.compile(r'\b(if|for|while|switch|catch)\s*\([^;{}]*\)\s*$')
LAMBDA_TAIL = re.compile(r'\]\s*(\([^;{}]*\))?\s*(mutable|->\s*[\w:<>]+|\s)*$')
NAME = re.compile(r'([\w:~]+)\s*\([^;{}]*\)[^;{}()]*$')


def function_bodies(path):
    text = blank_comments_and_strings(open(path, errors='replace').read())
    stack = []
    for m in re.finditer(r'[{}]', text):
        if m.group() == '{':
            before = text[max(0, m.start() - 300):m.start()]
            is_function = (FUNCTION_TAIL.search(before) and not CONTROL_TAIL.search(before)
                           and not LAMBDA_TAIL.search(before) and not any(f for _, f in stack))
            stack.append((m.start(), bool(is_function)))
        elif stack:
            start, is_function = stack.pop()
            if is_function:
                first = text.count('\n', 0, start) + 1
                last = text.count('\n', 0, m.start()) + 1
                names = NAME.findall(text[max(0, start - 400):start])
                yield last - first, first, names[-1] if names else '?'


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--limit', type=int, default=120)
    ap.add_argument('dirs', nargs='+')
    args = ap.parse_args()
    long_ones = []
    for d in args.dirs:
        for root, _, files in os.walk(d):
            for f in sorted(files):
                if f.endswith(('.cc', '.h')):
                    p = os.path.join(root, f)
                    long_ones += [(n, p, line, name) for n, line, name in function_bodies(p) if n > args.limit]
    for n, p, line, name in sorted(long_ones, reverse=True):
        print(f'{p}:{line}: {name} is {n} lines (limit {args.limit})')
    return 1 if long_ones else 0


if __name__ == '__main__':
    sys.exit(main())
