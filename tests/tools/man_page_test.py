#!/usr/bin/env python3
"""spancal(1) against the CLI's own help, so that the man page cannot drift from it.

Every entry of the man page (the line after .TP) names a command path, its options and its
positional arguments; each path must be a subcommand of `spancal` (its --help answers), each
option named in the entry (its first line or its text) must be in that subcommand's --help,
and the entry must not name more positionals than the subcommand takes. Every subcommand of
`spancal --help` must have an entry. Usage: man_page_test.py MAN_PAGE SPANCAL
"""
import itertools
from concurrent.futures import ThreadPoolExecutor
import re
import subprocess
import sys


def detroff(line):
    line = re.sub(r"^\.(B|BR|BI|I|IR|RB)\s+", "", line)
    line = line.replace("\\-", "-").replace('"', " ")
    return re.sub(r"\\f[BIRP]", "", line)


def entries(page):
    """(first line, body text) of every .TP entry in the command sections."""
    lines = page.splitlines()
    out, section = [], ""
    for i, l in enumerate(lines):
        if l.startswith(".SH"):
            section = l
        if l == ".TP" and "COMMANDS" in section and i + 1 < len(lines):
            body = []
            for b in lines[i + 2:]:
                if b.startswith(".TP") or b.startswith(".SH"):
                    break
                body.append(b)
            out.append((detroff(lines[i + 1]), detroff(" ".join(body))))
    return out


def parse(first):
    """Command path (a list of alternatives per level), options, positionals of an entry."""
    tokens = re.findall(r"\[|\]|\||,|[^\s\[\]|,]+", first)
    path, options, positionals = [], [], []
    in_command, after_option, alternative = True, False, False
    for t in tokens:
        if t in ("|", ","):
            alternative = in_command
            continue
        if t in ("[", "]"):
            after_option = False if t == "]" else after_option
            continue
        if t.startswith("-"):
            options.append(t)
            in_command, after_option = False, True
        elif in_command and re.fullmatch(r"[a-z][a-z-]*", t):
            if alternative and path:
                path[-1].append(t)
            else:
                path.append([t])
        elif after_option:
            pass  # the option's value (FILE, MS, yaml | json | kalibr)
        elif re.fullmatch(r"[A-Z][A-Z_]*", t):
            positionals.append(t)
            in_command = False
        alternative = False
    return path, options, positionals


_helps = {}


def help_of(spancal, words):
    key = tuple(words)
    if key not in _helps:
        r = subprocess.run([spancal, *words, "--help"], capture_output=True, text=True)
        _helps[key] = (r.returncode, r.stdout + r.stderr)
    return _helps[key]


def prefetch(spancal, paths):
    """Every --help at once: the program's start-up dominates on a loaded machine."""
    with ThreadPoolExecutor(max_workers=8) as pool:
        list(pool.map(lambda w: help_of(spancal, list(w)), paths))


def positional_count(help_text):
    m = re.search(r"Positionals:\n((?:  \S.*\n)+)", help_text)
    return len(m.group(1).splitlines()) if m else 0


def main():
    page_file, spancal = sys.argv[1], sys.argv[2]
    page = open(page_file, encoding="utf-8").read()
    failures, named = [], set()
    prefetch(spancal, [()] + [w for first, _ in entries(page)
                              for w in itertools.product(*parse(first)[0])])
    for first, body in entries(page):
        path, options, positionals = parse(first)
        if not path:
            failures.append(f"entry '{first}': names no command")
            continue
        helps = []
        for words in itertools.product(*path):
            named.add(words[0])
            code, text = help_of(spancal, list(words))
            if code != 0 or "Usage:" not in text or " ".join(words) not in text:
                failures.append(f"'{' '.join(words)}' (entry '{first.strip()}'): not a "
                                f"subcommand of spancal: {text.strip().splitlines()[:1]}")
                continue
            helps.append((words, text))
            for o in options:
                if not re.search(r"(?<![\w-])" + re.escape(o) + r"(?![\w-])", text):
                    failures.append(f"'{' '.join(words)}' has no option {o} (the man page names it)")
            if len(positionals) > positional_count(text):
                failures.append(f"'{' '.join(words)}': the man page names positionals "
                                f"{' '.join(positionals)}, the CLI takes "
                                f"{positional_count(text)}")
        for o in set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", body)) - set(options):
            if helps and not any(re.search(r"(?<![\w-])" + re.escape(o) + r"(?![\w-])", t)
                                 for _, t in helps):
                failures.append(f"entry '{first.strip()}': its text names {o}, which "
                                f"{', '.join(' '.join(w) for w, _ in helps)} lack(s)")
    code, top = help_of(spancal, [])
    listed = re.search(r"Subcommands:\n((?:  \S.*\n?)+)", top)
    for line in (listed.group(1).splitlines() if listed else []):
        name = line.split()[0]
        if name not in named:
            failures.append(f"spancal {name}: in `spancal --help` but not in the man page")
    if not listed:
        failures.append("spancal --help lists no subcommands: " + top[:200])
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print(f"ok   {page_file}: every command and option it names is in the CLI, and every "
              f"subcommand has an entry ({len(named)} commands)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
