"""``ascento``: the project's one command-line front door.

Each package contributes subcommands through Python entry points, so that a new tool plugs in
without editing this file:

- group ``ascento.commands``: ``NAME = module:add_parser``; ``add_parser(subparsers)`` adds one
  subparser named NAME and sets ``func`` (called with the parsed args, returns an exit code);
- group ``ascento.benchmarks``: the same, reached as ``ascento bench NAME``.
"""
from __future__ import annotations

import argparse
import sys
import traceback
from importlib.metadata import entry_points


def _load_group(group: str, subparsers: argparse._SubParsersAction) -> list[str]:
    """Add every plugin of ``group``. A plugin that fails to load does not take the other tools
    down: its subcommand stays listed as unavailable and, when run, prints why and fails."""
    names = []
    for ep in sorted(entry_points(group=group), key=lambda e: e.name):
        try:
            add_parser = ep.load()
            add_parser(subparsers)
        except Exception:  # noqa: BLE001 - reported when the subcommand is used
            failure = traceback.format_exc()
            broken = subparsers.add_parser(ep.name, help=f"(unavailable: {ep.value} failed to load)")
            broken.set_defaults(func=lambda args, failure=failure, ep=ep: _report_broken(ep, failure))
        names.append(ep.name)
    return names


def _report_broken(ep, failure: str) -> int:
    print(f"ascento: the '{ep.name}' command ({ep.value}) failed to load:\n{failure}",
          file=sys.stderr)
    return 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ascento",
        description="ascento-stack tools: simulated robot, training, evaluation, benchmarks, "
        "policy node and more. Run 'ascento COMMAND --help' for each.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    bench = sub.add_parser(
        "bench", help="benchmarks that print figures (JSON with --json)",
        description="Benchmarks. Each prints its figures; --json prints one JSON object.",
    )
    bench_sub = bench.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    _load_group("ascento.benchmarks", bench_sub)
    bench.set_defaults(func=lambda args: (bench.print_help(), 2)[1])
    _load_group("ascento.commands", sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
