#!/usr/bin/env python3
"""Checks that the docs (README.md, docs/*.md, tools/README.md) agree with the tree.

- Every relative link and image points at a file or directory that exists, and a link to a
  section of a Markdown file (FILE.md#anchor, or #anchor in the same file) at a heading there.
- A table after `<!-- check_docs: keys FILE.toml -->` names, in its first column, exactly the
  keys of that TOML file: every key in the table is in the file and every key of the file is in
  the table. A key written as a comment (`# key = ...`, an optional key shown but not set)
  counts as one of the file's keys. A cell may name several keys: `a.x`, `.y` is a.x and a.y.
- A table after `<!-- check_docs: states FILE.hpp -->` lists, as `#` and state, the members of
  that header's `enum class ApplianceState` (or `State`) in order, numbered from 0 (they are status_t.state).

Python 3.11+ standard library only (tomllib). Prints one line per problem and exits 1 if there
is any.
"""
import pathlib
import re
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent
MARKER = re.compile(r"<!--\s*check_docs:\s*(keys|states)\s+(\S+)\s*-->")
LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
CODE_SPAN = re.compile(r"`[^`]*`")
COMMENTED_KEY = re.compile(r"^\s*#\s*([A-Za-z_][A-Za-z0-9_]*)\s*=")
SECTION = re.compile(r"^\s*\[([A-Za-z0-9_.]+)\]\s*(#.*)?$")


def doc_files():
    files = [ROOT / "README.md", ROOT / "tools" / "README.md"]
    files += sorted((ROOT / "docs").glob("*.md"))
    return [f for f in files if f.exists()]


def rel(path):
    return path.relative_to(ROOT) if path.is_relative_to(ROOT) else path


def prose_lines(text):
    """(number, line) outside fenced code blocks, with inline code spans blanked."""
    fenced = False
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            yield number, CODE_SPAN.sub(lambda m: " " * len(m.group(0)), line)


def slug(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)  # a link keeps its text
    text = "".join(c for c in text if c.isalnum() or c in " -")
    return text.replace(" ", "-")


def check_links(path, problems):
    for number, line in prose_lines(path.read_text()):
        for match in LINK.finditer(line):
            target = match.group(1)
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:, ...
                continue
            file_part, _, anchor = target.partition("#")
            dest = (path.parent / file_part).resolve() if file_part else path
            where = f"{rel(path)}:{number}"
            if not dest.exists():
                problems.append(f"{where}: link to {target}: no such file")
                continue
            if anchor and dest.suffix == ".md" and anchor not in raw_anchors(dest):
                problems.append(f"{where}: link to {target}: no heading with that anchor in {rel(dest)}")


def raw_anchors(path):
    """The anchors of a Markdown file's headings (from the raw lines: a heading's code spans
    count in its anchor)."""
    seen = {}
    result = set()
    fenced = False
    for line in path.read_text().splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        match = None if fenced else re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
        if not match:
            continue
        base = slug(match.group(2))
        count = seen.get(base, 0)
        seen[base] = count + 1
        result.add(base if count == 0 else f"{base}-{count}")
    return result


def table_after(lines, start):
    """The rows (line number, cells) of the Markdown table that follows line index start."""
    i = start + 1
    while i < len(lines) and not lines[i].strip():
        i += 1
    rows = []
    while i < len(lines) and lines[i].lstrip().startswith("|"):
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", lines[i].strip())[1:-1]]
        rows.append((i + 1, cells))
        i += 1
    if len(rows) < 2 or not all(set(c) <= set(":- ") for c in rows[1][1]):
        return None
    return rows[2:]  # without the header and the separator


def toml_keys(path):
    """Every section.key of the file, set or shown as a comment, with its line."""
    keys = {}

    def walk(table, prefix):
        for key, value in table.items():
            name = f"{prefix}{key}"
            if isinstance(value, dict):
                walk(value, name + ".")
            else:
                keys.setdefault(name, None)

    with open(path, "rb") as f:
        walk(tomllib.load(f), "")
    section = ""
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if m := SECTION.match(line):
            section = m.group(1)
        elif m := COMMENTED_KEY.match(line):
            keys.setdefault(f"{section}.{m.group(1)}" if section else m.group(1), number)
    return keys


def table_keys(rows):
    """The keys a table's first column names, with their lines."""
    keys = {}
    for number, cells in rows:
        section = ""
        for name in re.findall(r"`([^`]+)`", cells[0] if cells else ""):
            if name.startswith(".") and section:
                name = section + name
            section = name.rsplit(".", 1)[0] if "." in name else ""
            keys[name] = number
    return keys


def check_keys(doc, number, rows, toml_path, problems):
    where = f"{rel(doc)}:{number}"
    in_file = toml_keys(toml_path)
    in_table = table_keys(rows)
    for key, line in in_table.items():
        if key not in in_file:
            problems.append(f"{rel(doc)}:{line}: key {key} is not in {rel(toml_path)}")
    for key in in_file:
        if key not in in_table:
            problems.append(f"{where}: {rel(toml_path)} has key {key}, the table does not")
    return len(in_table)


def enum_states(header):
    text = header.read_text()
    match = re.search(r"enum\s+class\s+(?:Appliance)?State\b[^{;]*\{(.*?)\};", text, re.S)
    if not match:
        return None
    body = re.sub(r"//[^\n]*|/\*.*?\*/", "", match.group(1), flags=re.S)
    names = []
    for item in body.split(","):
        item = item.strip()
        if not item:
            continue
        name, _, value = (p.strip() for p in item.partition("="))
        if value and int(value, 0) != len(names):
            return None  # explicit numbers that skip: not handled, say so
        names.append(name)
    return names


def check_states(doc, number, rows, header, problems):
    where = f"{rel(doc)}:{number}"
    states = enum_states(header)
    if states is None:
        problems.append(f"{where}: no plain `enum class ApplianceState` (numbered from 0) in {rel(header)}")
        return 0
    listed = []
    for line, cells in rows:
        names = re.findall(r"`([^`]+)`", cells[1]) if len(cells) > 1 else []
        if len(cells) < 2 or not cells[0].strip().isdigit() or len(names) != 1:
            problems.append(f"{rel(doc)}:{line}: a state row is | NUMBER | `name` | meaning |")
            continue
        listed.append((int(cells[0]), names[0]))
    expected = list(enumerate(states))
    if listed != expected:
        problems.append(f"{where}: the table lists {listed}, {rel(header)} has {expected}")
    return len(listed)


def main():
    problems = []
    checked_tables = 0
    docs = doc_files()
    for doc in docs:
        check_links(doc, problems)
        lines = doc.read_text().splitlines()
        for index, line in enumerate(lines):
            match = MARKER.search(line)
            if not match:
                continue
            kind, target = match.groups()
            source = ROOT / target
            where = f"{rel(doc)}:{index + 1}"
            if not source.is_file():
                problems.append(f"{where}: check_docs marker names {target}, which does not exist")
                continue
            rows = table_after(lines, index)
            if rows is None:
                problems.append(f"{where}: check_docs marker not followed by a table")
                continue
            if kind == "keys":
                check_keys(doc, index + 1, rows, source, problems)
            else:
                check_states(doc, index + 1, rows, source, problems)
            checked_tables += 1
    for p in problems:
        print(p)
    print(f"docs: {len(docs)} files, {checked_tables} checked tables, {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
