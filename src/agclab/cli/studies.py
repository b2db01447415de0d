"""``agclab studies``: the built-in studies, one line each."""

from __future__ import annotations

import argparse

from .common import command_parser, print_json

__all__ = ["add_studies_parser", "cmd_studies"]


def add_studies_parser(subparsers) -> argparse.ArgumentParser:
    """list the built-in studies (--study NAME) with a one-line description

    List the built-in studies that --study NAME accepts, each with its description (the TOML files
    in agclab/data; copy one as a starting point for --config).
    """
    p = command_parser(subparsers, "studies", add_studies_parser.__doc__)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object: {\"studies\": [{\"name\", \"description\", \"areas\", "
                        "\"file\"}, ...]}")
    return p


def cmd_studies(args) -> int:
    from ..builtin import study_info

    info = study_info()
    if args.json:
        print_json({"studies": info})
        return 0
    width = max(len(s["name"]) for s in info)
    for s in info:
        print(f"{s['name']:<{width}}  {s['description']}")
    return 0
