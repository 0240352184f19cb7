"""Part 2 of `design sphere --parts 6 --clearance 0.2 --fillet 1` rounded at 1 mm (tests/data, binary B-rep as a
fillet child hands it over: planes, sphere patches, 1 mm blend strips and the 1-3 um edges where they end),
for the tests that need a real rounded part (docs/design.md 17.22, 17.23)."""

from __future__ import annotations

import gzip
from pathlib import Path

import build123d as bd
from OCP.BinTools import BinTools
from OCP.TopoDS import TopoDS_Shape

DATA = Path(__file__).parent / "data" / "sphere6_clearance_fillet_part2.bin.gz"


def rounded_part(tmp_path: Path) -> bd.Solid:
    """The part read from tests/data (written unpacked into tmp_path first: BinTools reads a file)."""
    path = tmp_path / "part.bin"
    path.write_bytes(gzip.decompress(DATA.read_bytes()))
    shape = TopoDS_Shape()
    BinTools.Read_s(shape, str(path))
    return bd.Solid(shape)
