"""``ascento``: the project's one command-line front door.

Each package contributes subcommands through Python entry points, so that a new tool plugs in
without editing this file:

- group ``ascento.commands``: ``NAME = module:add_parser``; ``add_parser(subparsers)`` adds one
  subparser named NAME and sets ``func`` (called with the parsed args, returns an exit code);
- group ``ascento.benchmarks``: the same, reached as ``ascento bench NAME``.

Only the plugin a command line names is imported (``ascento sim`` must not pay for torch, which
the training plugins import); ``ascento --help`` and unknown names load them all.
"""
from __future__ import annotations

import argparse
import sys
import traceback
from importlib.metadata import entry_points


def _load_group(group: str, subparsers: argparse._SubParsersAction,
                only: str | None = None) -> list[str]:
    """Add the plugins of ``group`` (only the one named ``only``, if it is one of them). A plugin
    that fails to load does not take the other tools down: its subcommand stays listed as
    unavailable and, when run, prints why and fails."""
    names = []
    plugins = sorted(entry_points(group=group), key=lambda e: e.name)
    if only is not None and any(ep.name == only for ep in plugins):
        plugins = [ep for ep in plugins if ep.name == only]
    for ep in plugins:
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


def _named_words(argv: list[str]) -> list[str]:
    """The leading words of a command line (before its first option)."""
    words = []
    for word in argv:
        if word.startswith("-"):
            break
        words.append(word)
    return words


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The whole front door; with ``argv``, only the plugin it names is imported."""
    words = _named_words(list(argv)) if argv is not None else []
    command = words[0] if words else None
    benchmark = words[1] if command == "bench" and len(words) > 1 else None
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
    if command in (None, "bench"):
        _load_group("ascento.benchmarks", bench_sub, only=benchmark)
    bench.set_defaults(func=lambda args: (bench.print_help(), 2)[1])
    if command != "bench":
        _load_group("ascento.commands", sub, only=command)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
