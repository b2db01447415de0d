"""MkDocs hooks: pages generated from the code, so that they cannot drift from it.

* ``cli.md``: the command-line reference, rendered from ``agclab.cli.build_parser()`` (every
  subcommand's description, usage and options with their defaults);
* ``<!-- generated: toml-keys -->`` in ``toml.md``: the keys the TOML loader accepts and
  the unit kinds' parameters with their defaults (``agclab.config``, ``agclab.model``);
* the catalogue page (``catalogue.md``) joins the navigation when it exists.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]


def _this_tree() -> None:
    """Import agclab from the tree being built, not from another installed copy."""
    src = str(ROOT / "src")
    if sys.path[:1] != [src]:
        sys.path.insert(0, src)
    mod = sys.modules.get("agclab")
    if mod is not None and not str(getattr(mod, "__file__", "")).startswith(src):
        for name in [m for m in sys.modules if m == "agclab" or m.startswith("agclab.")]:
            del sys.modules[name]


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ").strip()


def _flags(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest}`"
    metavar = ""
    if action.nargs != 0:
        mv = action.metavar or (action.dest.upper() if not action.choices else "{" + ",".join(map(str, action.choices)) + "}")
        metavar = f" {mv}"
    return ", ".join(f"`{o}{metavar}`" for o in action.option_strings)


def cli_reference() -> str:
    """The ``agclab`` command line as Markdown, from the argparse parsers."""
    os.environ["COLUMNS"] = "78"  # argparse wraps the usage lines to this width: the same on every machine
    _this_tree()
    from agclab.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    out = ["# Command-line reference", "",
           "Generated from the argparse parsers of `agclab.cli` when the site is built "
           "(`agclab COMMAND --help` prints the same).  Every user error prints one line on "
           "stderr and exits with status 2; Ctrl-C exits with 130, SIGTERM with 143.", "",
           "```text", parser.format_usage().strip(), "```", ""]
    for name, p in sub.choices.items():
        out += [f"## agclab {name}", "", helps.get(name, "") or "", ""]
        if p.description:
            out += [p.description, ""]
        out += ["```text", p.format_usage().strip(), "```", "",
                "| option | what | default |", "|---|---|---|"]
        fmt = p._get_formatter()
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            text = fmt._expand_help(action) if action.help else ""
            default = action.default
            if action.nargs == 0 or default in (None, argparse.SUPPRESS):
                dflt = ""
            else:
                dflt = f"`{default}`"
            out.append(f"| {_cell(_flags(action))} | {_cell(text)} | {_cell(dflt)} |")
        out.append("")
    return "\n".join(out) + "\n"


def toml_keys() -> str:
    """Tables of the keys agclab.config accepts, and each unit kind's parameters."""
    _this_tree()
    from agclab import config
    from agclab.components.registry import spec_of
    from agclab.model import UNIT_DEFAULTS

    rows = [("top level", config._TOP), ("`[[areas]]`", config._AREA), ("`[[areas.units]]`", config._UNIT),
            ("`[[lines]]`", config._LINE), ("`[[facts]]`", config._FACTS_KEYS)]
    out = ["| table | keys |", "|---|---|"]
    for table, keys in rows:
        out.append(f"| {table} | {', '.join(f'`{k}`' for k in sorted(keys))} |")
    # a FACTS device's parameters are its kind's (a key the kind does not declare is refused)
    out[-1] = out[-1][:-2] + (", and the parameters its kind declares (the built-ins': "
                              + ", ".join(f"`{k}`" for k in sorted(config._FACTS_PARAMS)) + "; `kb = 0` for any kind) |")
    out += ["", "Unit parameters and their defaults (`agclab.model.UNIT_DEFAULTS`; a parameter left "
                "out takes its default):", "", "| unit kind | parameters (default) |", "|---|---|"]
    for kind, params in UNIT_DEFAULTS.items():
        name = spec_of(kind)  # the kind is its component class; its name is the registry's
        out.append(f"| `{name}` | {', '.join(f'`{k}` = {v:g}' for k, v in params.items())} |")
    return "\n".join(out) + "\n"


def on_config(config):
    if (Path(config["docs_dir"]) / "catalogue.md").exists():
        for section in config["nav"]:
            if isinstance(section, dict) and "User guide" in section:
                guide = section["User guide"]
                if not any(isinstance(e, dict) and "catalogue.md" in e.values() for e in guide):
                    at = next((i + 1 for i, e in enumerate(guide)
                               if isinstance(e, dict) and "components.md" in e.values()), len(guide))
                    guide.insert(at, {"Catalogue": "catalogue.md"})
    return config


def on_files(files, config):
    files.append(File.generated(config, "cli.md", content=cli_reference()))
    return files


def on_page_markdown(markdown, page, config, files):
    if "<!-- generated: toml-keys -->" in markdown:
        markdown = markdown.replace("<!-- generated: toml-keys -->", toml_keys())
    return markdown
