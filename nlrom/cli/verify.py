"""``nlrom verify FILE``: every dataset's checksum and the inputs hashes of a run result, a ROM
or a sweep catalogue (:func:`nlrom.io.integrity.verify`); one line, exit 0 when intact and 2
naming the damaged dataset or attribute."""

from __future__ import annotations

from pathlib import Path

from nlrom.errors import NlromInputError
from nlrom.cli.common import JSON, print_json


def register(verbs) -> None:
    p = verbs.add_parser(
        "verify", parents=[JSON], help="check every dataset's checksum and the inputs hashes of an nlrom HDF5 file"
    )
    p.add_argument("file", metavar="FILE", help="run result, ROM or sweep catalogue (catalogue.h5)")
    p.set_defaults(run=cmd_verify)


def verify_line(summary: dict) -> str:
    """The OK line of an intact file."""
    version = "" if summary["format_version"] is None else f" (format {summary['format_version']})"
    unchecked = summary["unchecked"]
    return (
        f"{summary['file']}: OK: {summary['kind']}{version}, inputs hashes intact, "
        f"{summary['datasets'] - len(unchecked)} of {summary['datasets']} datasets checksummed and intact, "
        f"{summary['bytes'] / 1e6:.1f} MB read" + (f"; without a checksum: {', '.join(unchecked)}" if unchecked else "")
    )


def cmd_verify(args) -> int:
    from nlrom.io.integrity import verify

    if not Path(args.file).is_file():
        what = "a folder" if Path(args.file).is_dir() else "no such file"
        raise NlromInputError(f"{args.file}: {what}; allowed: a run result, ROM or catalogue.h5 file")
    summary = verify(args.file)
    if args.json:
        print_json(summary)
    else:
        print(verify_line(summary))
    return 0
