"""The command reference of the docs, written from the commands' own parsers.

    python -m scripts.tools.command_reference                # print it
    python -m scripts.tools.command_reference --write docs/guide/command-reference.md

One table per command (option, arguments, default, meaning with units); the page
``docs/guide/command-reference.md`` is this output between its markers, and a
test checks that it still is.
"""

from __future__ import annotations

import argparse

from xec_nlp.cli import fit, solve, sweep

COMMANDS = (("xec-sweep", sweep.parser), ("xec-solve", solve.parser), ("xec-fit", fit._fit_parser))


def rows(parser):
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        names = ", ".join(f"`{o}`" for o in action.option_strings) or f"`{action.dest}`"
        if action.nargs == 0:
            args = ""
        elif action.choices:
            args = "{" + ",".join(map(str, action.choices)) + "}"
        else:
            meta = action.metavar or action.dest.upper()
            meta = " ".join(meta) if isinstance(meta, tuple) else meta
            args = meta + (" ..." if action.nargs in ("+", "*") else "")
        default = "" if action.default in (None, False, argparse.SUPPRESS) else f"{action.default}"
        text = (action.help or "").replace("|", "/").replace("%(default)s", default)
        yield f"| {names} | {args} | {default} | {text} |"


START, END = "<!-- command-reference -->", "<!-- /command-reference -->"


def reference() -> str:
    out = []
    for name, make in COMMANDS:
        parser = make()
        out.append(f"#### `{name}`\n\n{parser.description}\n")
        out.append("| option | arguments | default | meaning |\n|---|---|---|---|")
        out.extend(rows(parser))
        out.append(f"\n{parser.epilog}.\n")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description="The command reference of the docs.")
    ap.add_argument("--write", metavar="PAGE", help="replace the section between "
                                                      f"{START} and {END} of this file")
    args = ap.parse_args()
    if not args.write:
        print(reference())
        return
    with open(args.write) as fh:
        text = fh.read()
    head, rest = text.split(START, 1)
    tail = rest.split(END, 1)[1]
    with open(args.write, "w") as fh:
        fh.write(f"{head}{START}\n{reference()}{END}{tail}")


if __name__ == "__main__":
    main()
