"""App-level test of joints from members in FreeCAD (no GUI):

    freecadcmd -t test_app_joints -M <checkout>/tests/freecad

Two beams that meet in an L -> make_joint: one part per member, labels kept, members hidden, not deleted.
"""

import json
import sys
import time
import unittest

import FreeCAD as App

import coordasm_wb
from coordasm_wb.objects.assembly import parts_of, remove_parts


class TestJoint(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.doc = App.newDocument("CoordAsmJoint")
        cls.rail = cls.doc.addObject("Part::Box", "Rail")
        cls.rail.Length, cls.rail.Width, cls.rail.Height = 250, 60, 60
        cls.leg = cls.doc.addObject("Part::Box", "Leg")
        cls.leg.Length, cls.leg.Width, cls.leg.Height = 60, 250, 60
        cls.doc.recompute()
        cls.doc.UndoMode = 1
        t0 = time.perf_counter()
        cls.asm = coordasm_wb.make_joint([cls.rail, cls.leg])
        sys.stderr.write(f"\nTIMING TestJoint.make_joint {time.perf_counter() - t0:.2f} s\n")

    @classmethod
    def tearDownClass(cls):
        App.closeDocument(cls.doc.Name)

    def test_one_part_per_member(self):
        asm = self.asm
        self.assertTrue(asm.Valid, asm.Status)
        self.assertEqual(list(asm.Members), [self.rail, self.leg])
        self.assertIsNone(asm.Base)
        kids = parts_of(asm)
        self.assertEqual(len(kids), 2)
        self.assertTrue(kids[0].Label.endswith("Rail") and kids[1].Label.endswith("Leg"), [k.Label for k in kids])
        union = self.rail.Shape.fuse(self.leg.Shape).Volume  # 2 * 250*60*60 - 60^3
        self.assertAlmostEqual(union, 2 * 250 * 60 * 60 - 60**3, delta=1e-3)
        self.assertAlmostEqual(sum(k.Shape.Volume for k in kids) / union, 1.0, delta=1e-6)

    def test_default_directions_are_the_member_axes(self):
        dirs = [(round(v.x, 9), round(v.y, 9), round(v.z, 9)) for v in self.asm.Directions]
        self.assertEqual(dirs, [(1, 0, 0), (0, 1, 0)])
        # the Directions rows are the defaults the user kept: the record says they came from the members
        record = json.loads(self.asm.Report)
        self.assertEqual(record["inputs"]["directions_source"], {"kind": "members"})
        self.assertTrue(record["members"]["why"][0].startswith("long axis"), record["members"]["why"])

    def test_members_hidden_not_deleted(self):
        for m in (self.rail, self.leg):
            self.assertIs(self.doc.getObject(m.Name), m)
            self.assertFalse(m.Visibility)

    def test_bad_tool_radius_marks_the_feature(self):
        """A bad cnc3 input: the feature is marked with one line in the properties' names (not the CLI's flags,
        not core's exception class), the members and the other joint stay as they were.  ToolRadius 29 mm:
        no tooth fits, and the advice names TeethPerPair (it said "more faces", that option's old name) and ToolRadius."""
        names = sorted(o.Name for o in self.doc.Objects)
        asm = coordasm_wb.make_joint([self.rail, self.leg], process="cnc3", tool_radius=0.0, recompute=False)
        try:
            for radius, clearance, reason in (
                (0.0, 0.0, "ToolRadius must be a positive number of millimetres, got 0.0"),
                (40.0, 0.0, "ToolRadius 40 mm is too large for member 1 (Rail): its smallest section is 60 mm"),
                (3.0, 3.0, "Clearance 3.0 mm must be smaller than ToolRadius 3.0 mm"),
            ):
                asm.ToolRadius, asm.Clearance = radius, clearance
                self.doc.recompute()
                self.assertIn("Invalid", asm.State)
                self.assertTrue(asm.Status.startswith("Failed: " + reason), asm.Status)
                self.assertNotIn("\n", asm.Status)
                self.assertNotIn("--", asm.Status)
                self.assertEqual(parts_of(asm), [])
            asm.ToolRadius, asm.Clearance = 29.0, 0.0  # 2R < 60 mm fits the section, but no tooth fits the pair
            self.doc.recompute()
            self.assertIn("no buildable tooth fits between parts 1-2", asm.Status)
            # not "more faces"; and the tool that sets the teeth's width, by its property's name
            want = "or a larger TeethPerPair, or a smaller ToolRadius (cnc3 teeth are at least 2R + C = 58 mm wide))"
            self.assertTrue(asm.Status.endswith(want), asm.Status)
        finally:
            self.doc.undo()  # its creation (the recomputes above open no undo step)
        self.assertEqual(sorted(o.Name for o in self.doc.Objects), names)
        self.assertTrue(self.asm.Valid, self.asm.Status)

    def test_thin_rule_properties(self):
        """MinThickness 20 mm on the 60 mm beams: the thin-material rule refuses, the feature is marked with one
        line naming MinThickness and AllowThin; AllowThin keeps the thin parts (valid, Status says which) and
        core got tau = 20 (its record); a file without the two properties gets their defaults on load."""
        names = sorted(o.Name for o in self.doc.Objects)
        asm = coordasm_wb.make_joint([self.rail, self.leg], min_thickness=20.0, recompute=False)
        printed, print_error = [], App.Console.PrintError
        try:
            App.Console.PrintError = printed.append
            try:
                self.doc.recompute()
            finally:
                App.Console.PrintError = print_error
            self.assertIn("Invalid", asm.State)
            # every candidate refused: the Status keeps the first one's reason and counts the others, the
            # report view lists each on its own line
            more = r"seed 0 #1: .*\) \(and [1-9]\d* more candidates refused: see the report view\)$"
            self.assertRegex(asm.Status, more)
            self.assertNotIn("seed 0 #2", asm.Status)
            self.assertLess(len(asm.Status), 500, asm.Status)
            full = "".join(printed)
            self.assertEqual(full.count("\n  seed "), int(asm.Status.rsplit("(and ", 1)[1].split()[0]) + 1, full)
            self.assertIn("\n  seed 0 #2: ", full)
            self.assertTrue(
                asm.Status.startswith(
                    "Failed: the thin-material rule refused the parts: lower MinThickness (now 20 mm) or set "
                    "AllowThin to keep them thin; "
                ),
                asm.Status,
            )
            self.assertIn("thinner than 20 mm", asm.Status)
            self.assertNotIn("\n", asm.Status)
            self.assertEqual(parts_of(asm), [])
            asm.AllowThin = True
            self.doc.recompute()
            self.assertTrue(asm.Valid, asm.Status)
            self.assertRegex(asm.Status, r"^Valid: 2 parts in .* \(thin material allowed by AllowThin in part\(s\) \[")
            record = json.loads(asm.Report)
            self.assertEqual((record["thin_material"]["tau"], record["thin_material"]["ok"]), (20.0, False))
            self.assertTrue(record["inputs"]["allow_thin"])
            union = self.rail.Shape.fuse(self.leg.Shape).Volume
            self.assertAlmostEqual(sum(k.Shape.Volume for k in parts_of(asm)) / union, 1.0, delta=1e-6)
            asm.MinThickness = 1000.0  # longer than the joint's diagonal: core's input check, in the property's name
            self.doc.recompute()
            self.assertIn("Invalid", asm.State)
            self.assertTrue(asm.Status.startswith("Failed: MinThickness must be a finite length > 0"), asm.Status)
            self.assertNotIn("--", asm.Status)
            for name in ("MinThickness", "AllowThin"):
                asm.removeProperty(name)  # as if saved before the thin-material properties existed
            asm.Proxy.onDocumentRestored(asm)
            self.assertEqual((asm.MinThickness.Value, asm.AllowThin), (0.0, False))
        finally:
            remove_parts(asm)  # made by the recompute, outside the creation's undo step
            self.doc.undo()
        self.assertEqual(sorted(o.Name for o in self.doc.Objects), names)

    def test_bad_member_counts(self):
        with self.assertRaisesRegex(ValueError, "1 member"):
            coordasm_wb.make_joint([self.rail])
        with self.assertRaisesRegex(ValueError, "7 member"):
            coordasm_wb.make_joint([self.rail] * 7)

    def test_undo_redo_create(self):
        """Create joint is one undo step: undo takes the feature and its parts and shows the members; redo
        brings them back (runs last: the other tests use the joint)."""
        made = sorted(o.Name for o in self.doc.Objects)
        self.doc.undo()
        self.assertEqual(sorted(o.Name for o in self.doc.Objects), ["Leg", "Rail"])
        self.assertTrue(self.rail.Visibility and self.leg.Visibility)
        self.doc.redo()
        self.assertEqual(sorted(o.Name for o in self.doc.Objects), made)
        self.assertFalse(self.rail.Visibility or self.leg.Visibility)


class TestBoardDefaults(unittest.TestCase):
    """The create panel's member rows (make_joint.default_directions) for a carcass corner: the boards'
    outer face normals, the directions the board joint designs."""

    def test_panel_defaults_are_the_outer_normals(self):
        from coordasm_wb.make.make_joint import default_directions

        doc = App.newDocument("CoordAsmBoards")
        try:
            boxes = []
            for name, (x, y, z), (lx, ly, lz) in (
                ("Side", (0, 0, 0), (18, 100, 120)),
                ("Top", (0, 0, 120), (120, 100, 18)),
                ("Back", (0, 100, 0), (120, 18, 138)),
            ):
                b = doc.addObject("Part::Box", name)
                b.Length, b.Width, b.Height = lx, ly, lz
                b.Placement.Base = App.Vector(x, y, z)
                boxes.append(b)
            doc.recompute()
            dirs = [[round(c, 9) for c in d] for d in default_directions(boxes)]
            self.assertEqual(dirs, [[-1, 0, 0], [0, 0, 1], [0, 1, 0]])
        finally:
            App.closeDocument(doc.Name)
