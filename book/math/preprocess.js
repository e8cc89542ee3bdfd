#!/usr/bin/env node
// An mdbook preprocessor that typesets the book's TeX with KaTeX at build time.
//
// Why at build time: the pages then carry finished HTML and MathML, so a reader needs no script,
// no network (the fonts are copied next to the pages) and sees no flash of raw TeX; and a formula
// KaTeX cannot parse fails the build, naming its chapter and line, instead of showing red text.
//
// Syntax, as in pandoc and most Markdown engines:
//   $$ … $$  display math; the two `$$` may be on lines of their own, and the formula may span
//            lines;
//   $…$      inline math: the opening `$` is not followed by a space, the closing one is not
//            preceded by a space nor followed by a digit (so "$5 and $6" stays text);
//   \$       a literal dollar sign.
// Fenced and indented code blocks and inline code spans are left alone.
//
// Protocol (mdbook 0.5): `preprocess.js supports <renderer>` exits 0 for html; otherwise stdin
// holds `[context, book]` as JSON and stdout gets the book back.
"use strict";

const fs = require("fs");
const path = require("path");

let katex;
try {
  katex = require("katex");
} catch (e) {
  process.stderr.write(
    "book/math: KaTeX is not installed; run `npm ci --prefix book/math` (Node.js and npm)\n",
  );
  process.exit(1);
}

if (process.argv[2] === "supports") {
  process.exit(process.argv[3] === "html" ? 0 : 1);
}

// `preprocess.js --check FILE…`: typesets the files' math and reports every error, for writing
function check(files) {
  let failed = 0;
  for (const f of files) {
    try {
      chapter(fs.readFileSync(f, "utf8"), f);
    } catch (e) {
      if (!(e instanceof MathError)) throw e;
      process.stderr.write(`${e.message}\n`);
      failed += 1;
    }
  }
  process.exit(failed ? 1 : 0);
}

// Macros shared by every chapter: the discrete gradient's bar must sit over the ∇, not the H.
const MACROS = {
  "\\dgrad": "\\overline{\\nabla}",
  "\\T": "^{\\mathsf{T}}",
};

/** Every ASCII punctuation character in a text node becomes a numeric character reference, so
 * that the Markdown parser, which sees KaTeX's output as inline HTML with text between the tags,
 * cannot read emphasis, links, table pipes or smart quotes into it. */
function shield(html) {
  return html.replace(/(^|>)([^<]*)/g, (_, open, text) =>
    open + text.replace(/[!-\/:-@\[-`{-~]/g, (c) => (c === "&" || c === ";" || c === "#" ? c : `&#${c.charCodeAt(0)};`)),
  );
}

class MathError extends Error {}

/** `line` is the formula's first line in `file`; a parse error inside a formula of several
 * lines names the line it is on. */
function render(tex, display, file, line) {
  try {
    return shield(
      katex.renderToString(tex, {
        displayMode: display,
        throwOnError: true,
        strict: "error",
        output: "htmlAndMathml",
        macros: { ...MACROS },
      }),
    );
  } catch (e) {
    const at = typeof e.position === "number" ? line + (tex.slice(0, e.position).match(/\n/g) || []).length : line;
    throw new MathError(`${file}:${at}: ${e.message}\n  in: ${tex.trim()}`);
  }
}

/** The inline code spans of a run of text, each span's start mapped to its end (CommonMark: a
 * run of N backticks up to the next run of exactly N). */
function codeSpans(text) {
  const spans = new Map();
  const re = /`+/g;
  let m;
  while ((m = re.exec(text))) {
    const ticks = m[0];
    const close = new RegExp(`(?<!\`)${ticks}(?!\`)`, "g");
    close.lastIndex = m.index + ticks.length;
    const c = close.exec(text);
    if (!c) continue;
    spans.set(m.index, c.index + ticks.length);
    re.lastIndex = c.index + ticks.length;
  }
  return spans;
}

function inlineMath(text, file, line) {
  const spans = codeSpans(text);
  let out = "";
  let i = 0;
  while (i < text.length) {
    if (spans.has(i)) {
      out += codeSpan(text.slice(i, spans.get(i)));
      i = spans.get(i);
      continue;
    }
    const c = text[i];
    if (c === "\\" && text[i + 1] === "$") {
      out += "$";
      i += 2;
      continue;
    }
    if (c === "$" && text[i + 1] !== "$" && text[i + 1] !== undefined && !/\s/.test(text[i + 1])) {
      let j = i + 1;
      let end = -1;
      while (j < text.length) {
        if (spans.has(j)) break; // math does not run into code
        if (text[j] === "\\") {
          j += 2;
          continue;
        }
        if (text[j] === "$") {
          if (!/\s/.test(text[j - 1]) && !/[0-9]/.test(text[j + 1] || "")) end = j;
          break;
        }
        j += 1;
      }
      const at = line + (text.slice(0, i).match(/\n/g) || []).length;
      if (end < 0) {
        throw new MathError(`${file}:${at}: a $ that opens no formula (no closing $ in its paragraph); write \\$ for a dollar sign`);
      }
      const tex = text.slice(i + 1, end);
      const math = render(tex, false, file, at);
      // a short formula stays on one line with the punctuation around it ("(", "),"); a long
      // one may break after its relations and operators, as TeX breaks inline math
      const tail = text.slice(end + 1).match(/^[.,;:!?)\]’”'"]+/);
      const head = out.match(/[(\[‘“]+$/);
      if ((tail || head) && tex.length <= SHORT_FORMULA) {
        const before = head ? head[0] : "";
        out = out.slice(0, out.length - before.length);
        out += `<span class="math-nowrap">${shield(before)}${math}${tail ? shield(tail[0]) : ""}</span>`;
        i = end + 1 + (tail ? tail[0].length : 0);
      } else {
        out += math;
        i = end + 1;
      }
      continue;
    }
    out += c;
    i += 1;
  }
  return out;
}

const FENCE = /^(\s*)(```+|~~~+)/;

/** The longest formula (characters of TeX) kept on one line with its punctuation. */
const SHORT_FORMULA = 40;

/** An inline code span that holds a hyphen (`--set`, `exp1-friction`) as HTML whose words do
 * not break at the hyphen: the browser would otherwise split `--` from `numbers`. The text is
 * unchanged, so a command copied from the page is the command. */
function codeSpan(md) {
  const m = md.match(/^(`+)([\s\S]*)\1$/);
  if (!m || !m[2].includes("-")) return md;
  let body = m[2].replace(/\n/g, " ");
  // CommonMark strips one space on each side of a span that has one on both sides
  if (/^ .* $/.test(body) && body.trim() !== "") body = body.slice(1, -1);
  const esc = (t) => shield(t.replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;"));
  const words = body.split(" ").map((w) => (w.includes("-") ? `<span class="nowrap">${esc(w)}</span>` : esc(w)));
  return `<code>${words.join(" ")}</code>`;
}

/** A table row's cells that are a number, with or without a unit (`+2.26e-13`, `1.82 µs`), are
 * kept on one line: a narrow column would otherwise break them at the exponent's sign. */
function tableRow(line) {
  if (!/^\s*\|.*\|\s*$/.test(line) || /^\s*\|[\s:|-]+\|\s*$/.test(line)) return line;
  return line.replace(/\|([^|]*)(?=\|)/g, (cell, body) => {
    const t = body.trim();
    const number = /^[+\-−]?(\d[\d,.]*|\.\d+)([eE][+\-−]?\d+)?( ?[%µa-zA-Zμ·/²³⁻¹]{1,8})?$/;
    return number.test(t) && /[-−e ]/.test(t) ? `| <span class="nowrap">${t}</span> ` : cell;
  });
}

function chapter(content, file) {
  const lines = content.split("\n");
  const out = [];
  let fence = null; // the open fence's marker
  let para = []; // the lines of the current run of prose, as [lineNumber, text]
  const flush = () => {
    if (para.length === 0) return;
    // a run of prose is joined so that inline math may wrap lines
    out.push(...inlineMath(para.map(([, t]) => t).join("\n"), file, para[0][0]).split("\n"));
    para = [];
  };
  for (let n = 0; n < lines.length; n++) {
    const line = lines[n];
    const f = line.match(FENCE);
    if (fence) {
      out.push(line);
      if (f && f[2][0] === fence[0] && f[2].length >= fence.length && line.trim() === f[2]) fence = null;
      continue;
    }
    if (f) {
      flush();
      fence = f[2];
      out.push(line);
      continue;
    }
    const display = line.match(/^(\s*)\$\$(.*)$/);
    if (display) {
      flush();
      const indent = display[1];
      let tex = display[2];
      const start = n + 1;
      let closed = tex.trimEnd().endsWith("$$") && tex.trim().length >= 2;
      if (closed) {
        tex = tex.trimEnd().slice(0, -2);
      }
      while (!closed) {
        n += 1;
        if (n >= lines.length) throw new MathError(`${file}:${start}: $$ is never closed`);
        const l = lines[n];
        const e = l.lastIndexOf("$$");
        if (e >= 0 && l.slice(e + 2).trim() === "") {
          tex += "\n" + l.slice(0, e);
          closed = true;
        } else {
          tex += "\n" + l;
        }
      }
      // one line of HTML, ended by a blank line: CommonMark ends an HTML block only there
      out.push(`${indent}<div class="math-display">${render(tex, true, file, start)}</div>`, "");
      continue;
    }
    if (line.trim() === "") {
      flush();
      out.push(line);
      continue;
    }
    para.push([n + 1, tableRow(line)]);
  }
  flush();
  return out.join("\n");
}

function walk(items, visit) {
  for (const item of items || []) {
    if (item && item.Chapter) {
      visit(item.Chapter);
      walk(item.Chapter.sub_items, visit);
    }
  }
}

/** KaTeX's stylesheet and fonts, copied into the book's source so that the renderer ships them
 * with the pages (the theme's head.hbs links them). The copy is not committed. */
function copyAssets(root, src) {
  const dir = path.dirname(require.resolve("katex/dist/katex.min.css"));
  const target = path.join(root, src, "katex");
  fs.mkdirSync(path.join(target, "fonts"), { recursive: true });
  fs.copyFileSync(path.join(dir, "katex.min.css"), path.join(target, "katex.min.css"));
  for (const f of fs.readdirSync(path.join(dir, "fonts"))) {
    fs.copyFileSync(path.join(dir, "fonts", f), path.join(target, "fonts", f));
  }
}

function main() {
  const [context, book] = JSON.parse(fs.readFileSync(0, "utf8"));
  const src = (context.config && context.config.book && context.config.book.src) || "src";
  copyAssets(context.root, src);
  const errors = [];
  walk(book.items || book.sections, (ch) => {
    if (typeof ch.content !== "string") return;
    const file = path.join(src, ch.source_path || ch.path || ch.name);
    try {
      ch.content = chapter(ch.content, file);
    } catch (e) {
      if (!(e instanceof MathError)) throw e;
      errors.push(e.message);
    }
  });
  if (errors.length) {
    process.stderr.write(errors.map((e) => `ERROR math: ${e}\n`).join(""));
    process.exit(1);
  }
  process.stdout.write(JSON.stringify(book));
}

if (require.main === module) {
  if (process.argv[2] === "--check") check(process.argv.slice(3));
  else main();
}

module.exports = { chapter, inlineMath };
