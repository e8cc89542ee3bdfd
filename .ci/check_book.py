#!/usr/bin/env python3
"""Builds the book and fails on anything mdbook only logs, and on broken links in the result.

Usage: python3 .ci/check_book.py [BOOK_DIR]   (default: book)

Fails (exit 1) when
  * `mdbook build` exits non-zero or logs an ERROR or WARN line (a missing include, a missing
    chapter: mdbook reports these and still exits 0);
  * a built page still contains an unexpanded `{{#...}}` directive;
  * a relative href or src in a built page points at a file that does not exist (an image, a
    chapter), or at a #fragment that the target page does not define;
  * a chapter holds a formula left as code: a fenced block without a language (or `text`) that
    is not an include and contains mathematical notation (write it as $$ … $$ TeX, which
    book/math/preprocess.js typesets; KaTeX errors fail the build with their chapter and line),
    or an inline code span with mathematical notation that does not quote a generated transcript
    (write it as $…$).

KaTeX is installed into book/math/node_modules with `npm ci` when it is missing.
"""

import html.parser
import os
import re
import subprocess
import sys
import urllib.parse

LOG_PROBLEM = re.compile(r"^\s*(\[?(ERROR|WARN)\]?)\b|^\S*\s+(ERROR|WARN)\s")


class Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.links = []
        self.ids = set()

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if value is None:
                continue
            if name == "id" or (tag == "a" and name == "name"):
                self.ids.add(value)
            if name in ("href", "src"):
                self.links.append((tag, value))


# notation that only a formula uses: operators, relations, Greek letters, sub- and superscripts,
# combining accents (the dot of a time derivative, the bar of a discrete gradient)
MATH = re.compile("[\u2200-\u22ff\u2a80-\u2aff\u0391-\u03c9\u2070-\u209c\u00b2\u00b3\u00b9\u00bd\u1d40-\u1dbf\u0300-\u036f]")
FENCE = re.compile(r"^\s*(```+|~~~+)\s*([\w-]*)")


def formula_blocks(src):
    """Fenced blocks of prose chapters that hold mathematics as monospace text."""
    problems = []
    for root, _, files in os.walk(src):
        for f in sorted(files):
            if not f.endswith(".md"):
                continue
            path = os.path.join(root, f)
            with open(path, encoding="utf-8") as fh:
                lines = fh.read().split("\n")
            i = 0
            while i < len(lines):
                m = FENCE.match(lines[i])
                if not m:
                    i += 1
                    continue
                start, marker, lang = i, m.group(1), m.group(2)
                i += 1
                body = []
                while i < len(lines) and not lines[i].strip().startswith(marker):
                    body.append(lines[i])
                    i += 1
                i += 1
                text = "\n".join(body)
                if lang in ("", "text") and "{{#" not in text and MATH.search(text):
                    problems.append(
                        f"{os.path.relpath(path, src)}:{start + 1}: a formula left as code "
                        f"(`{MATH.search(text).group(0)}`): write it as $$ … $$ TeX"
                    )
    return problems


def inline_formulas(src):
    """Inline code spans of the chapters that hold mathematics (write it as $…$ TeX), except
    those quoting what a command printed: a span found verbatim in a generated transcript."""
    generated = ""
    gen_dir = os.path.join(src, "generated")
    for f in sorted(os.listdir(gen_dir)) if os.path.isdir(gen_dir) else []:
        with open(os.path.join(gen_dir, f), encoding="utf-8") as fh:
            generated += fh.read()
    problems = []
    for root, _, files in os.walk(src):
        if os.path.relpath(root, src).split(os.sep)[0] in ("generated", "measured"):
            continue
        for f in sorted(files):
            if not f.endswith(".md"):
                continue
            path = os.path.join(root, f)
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
            prose = re.sub(r"^\s*(```+|~~~+).*?^\s*\1", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.M | re.S)
            for m in re.finditer(r"`([^`\n]+)`", prose):
                span = m.group(1)
                if MATH.search(span) and span not in generated:
                    line = prose[: m.start()].count("\n") + 1
                    problems.append(
                        f"{os.path.relpath(path, src)}:{line}: a formula in inline code (`{span}`): write it as $…$ TeX"
                    )
    return problems


def install_katex(book):
    math = os.path.join(book, "math")
    if not os.path.isdir(os.path.join(math, "node_modules", "katex")):
        subprocess.run(["npm", "ci", "--prefix", math, "--no-audit", "--no-fund", "--loglevel=error"], check=True)


def build(book):
    p = subprocess.run(["mdbook", "build", book], capture_output=True, text=True)
    log = (p.stdout + p.stderr).splitlines()
    for line in log:
        print(line)
    problems = [line for line in log if LOG_PROBLEM.search(line)]
    if p.returncode != 0:
        problems.append(f"mdbook build exited with {p.returncode}")
    return problems


def parse_pages(out):
    pages = {}
    for root, _, files in os.walk(out):
        for f in files:
            if f.endswith(".html"):
                path = os.path.normpath(os.path.join(root, f))
                with open(path, encoding="utf-8") as fh:
                    text = fh.read()
                page = Page()
                page.feed(text)
                pages[path] = (page, text)
    return pages


def check_links(out, pages):
    problems = []
    for path, (page, text) in sorted(pages.items()):
        rel = os.path.relpath(path, out)
        if "{{#" in text:
            problems.append(f"{rel}: an unexpanded mdbook directive ({{{{#...}}}})")
        for tag, link in page.links:
            if tag == "base":
                continue  # 404.html's <base href="/"> for a served site
            parts = urllib.parse.urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith("//"):
                continue  # external: not checked (the build machine has no network)
            target = path
            if parts.path:
                local = urllib.parse.unquote(parts.path)
                start = out if local.startswith("/") else os.path.dirname(path)
                target = os.path.normpath(os.path.join(start, local.lstrip("/")))
                if os.path.isdir(target):
                    target = os.path.join(target, "index.html")
                if not os.path.exists(target):
                    problems.append(f"{rel}: <{tag}> {link}: no such file")
                    continue
            if parts.fragment and target in pages:
                frag = urllib.parse.unquote(parts.fragment)
                if frag not in pages[target][0].ids:
                    problems.append(f"{rel}: <{tag}> {link}: no id '{frag}' in {os.path.relpath(target, out)}")
    return problems


def main():
    book = sys.argv[1] if len(sys.argv) > 1 else "book"
    install_katex(book)
    problems = formula_blocks(os.path.join(book, "src")) + inline_formulas(os.path.join(book, "src"))
    problems += build(book)
    out = os.path.join(book, "book")
    pages = parse_pages(out)
    if not pages:
        problems.append(f"no HTML pages in {out}")
    problems += check_links(out, pages)
    if problems:
        print(f"\nthe book has {len(problems)} problem(s):", file=sys.stderr)
        for p in problems:
            print(f"  {p}", file=sys.stderr)
        return 1
    print(f"the book built cleanly: {len(pages)} pages, every internal link and image resolves")
    return 0


if __name__ == "__main__":
    sys.exit(main())
