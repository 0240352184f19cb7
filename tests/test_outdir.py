"""The output folder (core.io.outdir): checked before work, built whole, swapped in, earlier designs replaced,
files we did not write kept, nothing left behind on failure.  No geometry: `build` writes plain files."""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
from pathlib import Path

import pytest

from core.io import outdir
from core.io.outdir import OutDirError, check_out_dir, replaced_note, write_out_dir


@pytest.fixture
def systmp(tmp_path, monkeypatch) -> Path:
    """A private system temp dir on the same filesystem, so leftovers there can be seen."""
    d = tmp_path / "systmp"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


def _design(names: list[str], tag: str):
    """A build function writing `names` (design.json last, with its "written" list) and tagging each file."""

    def build(stage: Path) -> list[str]:
        for n in names:
            (stage / n).parent.mkdir(parents=True, exist_ok=True)
            (stage / n).write_text(tag)
        written = sorted(names + ["design.json"])
        (stage / "design.json").write_text(json.dumps({"format": "coordasm-design/1", "tag": tag, "written": written}))
        return written

    return build


def _leftovers(*folders: Path) -> list[str]:
    return [str(p) for f in folders for p in f.glob(f"{outdir.STAGING_PREFIX}*")]


def test_new_folder_written_whole_nothing_left(tmp_path, systmp):
    out = tmp_path / "a" / "b" / "out"
    plan = check_out_dir(out)
    assert not plan.exists and plan.swap
    names = write_out_dir(plan, _design(["assembly.step", "part_1.stl"], "new"))
    assert sorted(p.name for p in out.iterdir()) == names == ["assembly.step", "design.json", "part_1.stl"]
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~umask  # the user's usual mode, not mkdtemp's 0700
    assert not _leftovers(systmp, out.parent)


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_earlier_design_replaced_user_files_kept(tmp_path, systmp, monkeypatch, exchange):
    swaps = []
    real_exchange = outdir._exchange

    def spy(a, b):
        swaps.append(real_exchange(a, b) if exchange else False)
        return swaps[-1]

    monkeypatch.setattr(outdir, "_exchange", spy)
    out = tmp_path / "out"
    write_out_dir(check_out_dir(out), _design(["assembly.step", "part_1.stl", "part_5.stl", "assembly.3mf"], "old"))
    (out / "notes.txt").write_text("mine")  # a file the user put there
    plan = check_out_dir(out)
    assert plan.exists and plan.foreign == ["notes.txt"] and "part_5.stl" in plan.previous
    names = write_out_dir(plan, _design(["assembly.step", "part_1.stl"], "new"))
    assert sorted(p.name for p in out.iterdir()) == ["assembly.step", "design.json", "notes.txt", "part_1.stl"]
    assert (out / "notes.txt").read_text() == "mine" and (out / "assembly.step").read_text() == "new"
    assert replaced_note(plan, names) == f"replaced an earlier design in {out} (removed 2 files)"
    assert not _leftovers(systmp, tmp_path)
    assert swaps == [exchange]  # one swap of the whole folder (renameat2 on this Linux, else two renames)


@pytest.mark.parametrize("swap", [True, False], ids=["swap", "in-place"])
def test_earlier_cnc_steps_removed_user_files_in_cnc_kept(tmp_path, systmp, swap):
    """A cnc3 design writes cnc/<part>.step: the next design into the folder removes them (they were left,
    stale, beside it), keeps a file the user put in cnc/, and drops cnc/ when nothing else is in it."""
    out = tmp_path / "out"
    write_out_dir(check_out_dir(out), _design(["assembly.step", "cnc/rail_x.step", "cnc/rail_y.step"], "old"))
    plan = check_out_dir(out)
    assert plan.previous == ["assembly.step", "cnc/rail_x.step", "cnc/rail_y.step", "design.json"]
    write_out_dir(dataclasses.replace(plan, swap=swap), _design(["assembly.step", "cnc/leg.step"], "new"))
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == [
        "assembly.step",
        "cnc",
        "cnc/leg.step",
        "design.json",
    ]
    (out / "cnc" / "toolpath.nc").write_text("mine")
    plan = check_out_dir(out)
    assert plan.foreign == ["cnc/toolpath.nc"]
    write_out_dir(dataclasses.replace(plan, swap=swap), _design(["assembly.step"], "plain"))
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == [
        "assembly.step",
        "cnc",
        "cnc/toolpath.nc",
        "design.json",
    ]
    assert (out / "cnc" / "toolpath.nc").read_text() == "mine"
    (out / "cnc" / "toolpath.nc").unlink()
    write_out_dir(check_out_dir(out), _design(["assembly.step", "cnc/a.step"], "cnc"))
    write_out_dir(dataclasses.replace(check_out_dir(out), swap=swap), _design(["assembly.step"], "plain"))
    assert sorted(p.name for p in out.iterdir()) == ["assembly.step", "design.json"]  # the emptied cnc/ too
    assert not _leftovers(systmp, tmp_path, out)


def test_in_place_commit_when_only_out_is_writable(tmp_path, systmp):
    out = tmp_path / "out"
    write_out_dir(check_out_dir(out), _design(["assembly.step", "part_5.stl"], "old"))
    os.mkdir(out / "user_folder")  # a folder we did not write forces the in-place commit (it cannot be linked)
    plan = check_out_dir(out)
    assert plan.swap is False
    write_out_dir(plan, _design(["assembly.step"], "new"))
    assert sorted(p.name for p in out.iterdir()) == ["assembly.step", "design.json", "user_folder"]
    assert json.loads((out / "design.json").read_text())["tag"] == "new"
    assert not _leftovers(systmp, tmp_path, out)


def test_failed_build_leaves_old_design_intact(tmp_path, systmp):
    out = tmp_path / "out"
    write_out_dir(check_out_dir(out), _design(["assembly.step"], "old"))
    before = {p.name: p.read_text() for p in out.iterdir()}

    def broken(stage: Path) -> list[str]:
        (stage / "assembly.step").write_text("half")
        raise RuntimeError("export failed")

    for plan in (check_out_dir(out), dataclasses.replace(check_out_dir(out), swap=False)):
        with pytest.raises(RuntimeError, match="export failed"):
            write_out_dir(plan, broken)
        assert {p.name: p.read_text() for p in out.iterdir()} == before
        assert not _leftovers(systmp, tmp_path, out)


def test_bad_out_refused_before_any_work(tmp_path):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "dang").symlink_to(tmp_path / "nowhere")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "thesis.pdf").write_text("x")
    (tmp_path / "fake").mkdir()
    (tmp_path / "fake" / "design.json").write_text('{"format": "other"}')
    cases = {
        tmp_path / "afile": "is a file, not a folder",
        tmp_path / "afile" / "x": "which is a file, not a folder",
        tmp_path / "dang": "dangling symbolic link",
        tmp_path / "busy": "no CoordAsm design.json",
        tmp_path / "fake": "no CoordAsm design.json",
        Path("/proc/coordasm_out"): "is not writable",  # read-only even for root
        "  ": "--out is empty",
    }
    for out, match in cases.items():
        with pytest.raises(OutDirError, match=match):
            check_out_dir(out)
    assert sorted(p.name for p in (tmp_path / "busy").iterdir()) == ["thesis.pdf"]
