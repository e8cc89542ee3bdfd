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


def chapters(src):
    """(path relative to `src`, whether it is generated, its text) of every Markdown file."""
    for root, _, files in os.walk(src):
        generated = os.path.relpath(root, src).split(os.sep)[0] in ("generated", "measured")
        for f in sorted(files):
            if f.endswith(".md"):
                path = os.path.join(root, f)
                with open(path, encoding="utf-8") as fh:
                    yield os.path.relpath(path, src), generated, fh.read()


def split_fences(text):
    """The text's fenced blocks as (first line, language, body), and its prose with every block's
    lines blanked (so that line numbers still count)."""
    lines, blocks, i = text.split("\n"), [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, marker, lang = i, m.group(1), m.group(2)
        i += 1
        while i < len(lines) and not lines[i].strip().startswith(marker):
            i += 1
        blocks.append((start + 1, lang, "\n".join(lines[start + 1 : i])))
        lines[start : i + 1] = [""] * (min(i + 1, len(lines)) - start)
        i += 1
    return blocks, "\n".join(lines)


def formulas_left_as_code(src):
    """Mathematics written as monospace text: a fenced block without a language (or `text`) that
    is not an include, or, in a chapter written by hand, an inline code span, unless the span
    quotes what a command printed (found verbatim in a generated transcript)."""
    printed = ""
    gen_dir = os.path.join(src, "generated")
    for f in sorted(os.listdir(gen_dir)) if os.path.isdir(gen_dir) else []:
        with open(os.path.join(gen_dir, f), encoding="utf-8") as fh:
            printed += fh.read()
    problems = []
    for rel, generated, text in chapters(src):
        blocks, prose = split_fences(text)
        for line, lang, body in blocks:
            found = MATH.search(body)
            if lang in ("", "text") and "{{#" not in body and found:
                problems.append(f"{rel}:{line}: a formula left as code (`{found.group(0)}`): write it as $$ … $$ TeX")
        if generated:
            continue
        for number, line in enumerate(prose.split("\n"), 1):
            for span in re.findall(r"`([^`\n]+)`", line):
                if MATH.search(span) and span not in printed:
                    problems.append(f"{rel}:{number}: a formula in inline code (`{span}`): write it as $…$ TeX")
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
    problems = formulas_left_as_code(os.path.join(book, "src"))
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
