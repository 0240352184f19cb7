"""App-level tests of the CoordAsm workbench, run inside FreeCAD (no GUI):

    freecadcmd -t test_app -M <checkout>/tests/freecad      (with the checkout linked as Mod/CoordAsm)

tests/test_freecad_integration.py runs this with a fresh HOME.  rc 1 on any failure.
"""

import json
import math
import os
import time
import shutil
import sys
import tempfile
import types
import unittest

import FreeCAD as App
import Part

import coordasm_wb
from coordasm_wb import env
from coordasm_wb.objects.assembly import TYPE, parts_of

TETRA = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
PLANAR = [(1, 0, 0), (-0.5, 0.8660254037844386, 0), (-0.5, -0.8660254037844386, 0)]
RADIUS = 40.0


class Timed(unittest.TestCase):
    """Prints how long each test took (the suite has a time budget)."""

    def setUp(self):
        self._t0 = time.perf_counter()

    def tearDown(self):
        sys.stderr.write(f"\nTIMING {self.id()} {time.perf_counter() - self._t0:.2f} s\n")


def _tmpdir():
    return tempfile.mkdtemp(prefix="coordasm_fc_")


class TestEnvironment(Timed):
    def test_venv_found_and_ordered(self):
        state = env.setup()
        self.assertTrue(state.ok, state.problems)
        self.assertEqual(os.path.realpath(state.venv), os.path.join(env.checkout_dir(), ".venv"))
        sp = state.site_packages
        first_system = next(
            i
            for i, p in enumerate(sys.path)
            if os.path.basename(os.path.normpath(p)) in ("dist-packages", "site-packages") and p != sp
        )
        self.assertLess(sys.path.index(sp), first_system, "venv must come before Debian's dist-packages")
        mod = next(i for i, p in enumerate(sys.path) if os.path.realpath(p) == env.checkout_dir())
        self.assertLess(mod, sys.path.index(sp), "our Mod folder must come before the venv")
        import core
        import numpy

        self.assertTrue(os.path.realpath(core.__file__).startswith(env.checkout_dir()))
        self.assertTrue(os.path.realpath(numpy.__file__).startswith(os.path.realpath(sp)), numpy.__file__)

    def test_env_var_and_preference_override(self):
        from coordasm_wb import preferences

        old_env = os.environ.pop(env.ENV_VAR, None)
        try:
            preferences.set("VenvPath", "/nonexistent/pref-venv")
            path, source = env.candidate_venv()
            self.assertEqual(source.split()[0], "preference")
            self.assertEqual(path, "/nonexistent/pref-venv")
            os.environ[env.ENV_VAR] = "/nonexistent/env-venv"
            state = env.setup(force=True)  # env var beats the preference
            self.assertFalse(state.ok)
            msg = env.report_message(state)
            self.assertIn("/nonexistent/env-venv", msg)
            self.assertIn("COORDASM_VENV", msg)
            with self.assertRaises(env.CoreUnavailable):
                env.require_core()
        finally:
            preferences.set("VenvPath", "")
            os.environ.pop(env.ENV_VAR, None)
            if old_env is not None:
                os.environ[env.ENV_VAR] = old_env
            self.assertTrue(env.setup(force=True).ok)

    def test_foreign_core_is_detected(self):
        ours = sys.modules["core"]
        fake = types.ModuleType("core")
        fake.__file__ = "/somewhere/else/core/__init__.py"
        sys.modules["core"] = fake
        try:
            msg = env.check_core(env.checkout_dir())
        finally:
            sys.modules["core"] = ours
        self.assertIn("foreign package named 'core'", msg)
        self.assertIsNone(env.check_core(env.checkout_dir()))


class TestAssembly(Timed):
    """One design shared by the tests (the pipeline is the slow part); each test restores what it changes."""

    @classmethod
    def setUpClass(cls):
        t0 = time.perf_counter()
        cls.tmp = _tmpdir()
        cls.doc = App.newDocument("CoordAsmTest")
        cls.doc.UndoMode = 1
        cls.ball = cls.doc.addObject("Part::Sphere", "Ball")
        cls.ball.Radius = RADIUS
        cls.doc.recompute()
        # K = 3 in a plane: about 2 s per design (K = 4 about 10 s; it is tested once, in the change test)
        cls.asm = coordasm_wb.make_assembly(cls.ball, PLANAR, teeth_per_pair=3, seed=0)
        sys.stderr.write(f"\nTIMING TestAssembly.setUpClass {time.perf_counter() - t0:.2f} s\n")

    @classmethod
    def tearDownClass(cls):
        App.closeDocument(cls.doc.Name)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def assert_valid_design(self, asm, n_parts, volume):
        self.assertNotIn("Invalid", asm.State, asm.Status)
        self.assertTrue(asm.Valid, asm.Status)
        self.assertTrue(asm.Status.startswith("Valid"), asm.Status)
        kids = parts_of(asm)
        self.assertEqual(len(kids), n_parts)
        self.assertEqual([k.CoordAsmPartIndex for k in kids], list(range(n_parts)))
        vols = [k.Shape.Volume for k in kids]
        self.assertTrue(all(v > 0 for v in vols))
        self.assertAlmostEqual(sum(vols) / volume, 1.0, delta=1e-5)  # the parts tile the base
        self.assertTrue(all(len(k.Shape.Solids) == 1 and k.Shape.isValid() for k in kids))
        self.assertEqual(len({tuple(round(c, 3) for c in k.CoordAsmColor[:3]) for k in kids}), n_parts)
        self.assertEqual(len({k.Label for k in kids}), n_parts)
        report = json.loads(asm.Report)
        self.assertTrue(report["valid"])
        self.assertTrue(report["verification"]["unique_coordinate_motion"])

    def test_create(self):
        asm = self.asm
        self.assertEqual(asm.TypeId, "Part::FeaturePython")
        self.assertEqual(asm.Proxy.Type, TYPE)
        self.assertTrue(asm.hasExtension("App::GroupExtensionPython"))
        self.assertEqual(asm.Base, self.ball)
        self.assertEqual(len(asm.Directions), 3)
        self.assert_valid_design(asm, 3, self.ball.Shape.Volume)
        self.assertIn("ReadOnly", asm.getEditorMode("Status"))
        self.assertIn("ReadOnly", asm.getEditorMode("Report"))
        self.assertEqual(len(asm.Shape.Solids), 3)

    def test_recompute_does_not_loop(self):
        before = [k.Shape.Volume for k in parts_of(self.asm)]
        self.doc.recompute()
        self.assertFalse([o.Name for o in self.doc.Objects if "Touched" in o.State])
        self.assertEqual(before, [k.Shape.Volume for k in parts_of(self.asm)])

    def test_change_property_reshapes(self):
        asm, vol = self.asm, self.ball.Shape.Volume
        self.assert_valid_design(asm, 3, vol)
        self.assertEqual(asm.Preset, "Custom")  # explicit directions
        before = [k.Shape.copy() for k in parts_of(asm)]
        try:
            asm.Preset = "Tetrahedral 4"  # more parts: a child is added, all are reshaped
            self.assertEqual(len(asm.Directions), 4)
            self.assertAlmostEqual(asm.Directions[0].dot(App.Vector(1, 1, 1).normalize()), 1.0, places=9)
            self.doc.recompute([asm])
            self.assert_valid_design(asm, 4, vol)
            for k, d in zip(parts_of(asm), asm.Directions):
                self.assertLess((k.CoordAsmDirection - d).Length, 1e-9)
            self.assertFalse(any(k.Shape.isSame(b) for k, b in zip(parts_of(asm), before)))
        finally:
            asm.Directions = [App.Vector(*d) for d in PLANAR]  # fewer parts: the extra child leaves
            self.assertEqual(asm.Preset, "Custom")  # a hand-edited list is no longer the preset
            self.doc.recompute([asm])
        self.assert_valid_design(asm, 3, vol)
        self.assertEqual(len([o for o in self.doc.Objects if hasattr(o, "CoordAsmPartIndex")]), 3)

    def test_failed_recompute_keeps_document(self):
        asm = self.asm
        before = [(k.Name, k.Shape.Volume) for k in parts_of(asm)]
        face = self.doc.addObject("Part::Feature", "JustAFace")
        face.Shape = Part.makePlane(10, 10)
        try:
            asm.Base = face
            self.doc.recompute([asm])
            self.assertIn("Invalid", asm.State)
            self.assertTrue(asm.Status.startswith("Failed"), asm.Status)
            self.assertIn("has no solid", asm.Status)
            self.assertFalse(asm.Valid)
            self.assertEqual(before, [(k.Name, k.Shape.Volume) for k in parts_of(asm)])
        finally:
            asm.Base = self.ball
            self.doc.recompute([asm])
            self.doc.removeObject(face.Name)
        self.assert_valid_design(asm, 3, self.ball.Shape.Volume)

    def test_protected_faces_become_regions(self):
        from coordasm_wb.objects.assembly import protected_faces

        box = self.doc.addObject("Part::Box", "ProtectBox")
        box.recompute()
        try:
            fake = types.SimpleNamespace(Base=box, Protected=[(box, ["Face6"])])
            (region,) = protected_faces(fake)
            pad = 0.01 * box.Shape.BoundBox.DiagonalLength
            self.assertAlmostEqual(region["min"][2], 10 - pad)  # the top face (z = 10), padded to a slab
            self.assertAlmostEqual(region["max"][2], 10 + pad)
            self.assertAlmostEqual(region["max"][0], 10 + pad)
            with self.assertRaises(ValueError):
                protected_faces(types.SimpleNamespace(Base=box, Protected=[(box, ["Edge1"])]))
        finally:
            self.doc.removeObject(box.Name)

    def test_bad_arguments(self):
        with self.assertRaises(ValueError):
            coordasm_wb.make_assembly(self.ball, [(1, 0, 0)])
        with self.assertRaises(ValueError):
            coordasm_wb.make_assembly(self.ball, [(1, 0, 0), (0, 0, 0), (0, 0, 0)])  # two held parts: duplicates
        with self.assertRaises(ValueError):
            coordasm_wb.make_assembly(self.ball, TETRA, teeth_per_pair=0)
        with self.assertRaises(ValueError):
            coordasm_wb.make_assembly(self.ball, preset="Dodecahedral 12")
        self.assertEqual(len([o for o in self.doc.Objects if hasattr(o, "Proxy")]), 1)

    def test_teeth_per_pair_bounds_and_migration(self):
        from coordasm_wb.objects import properties

        with self.assertRaises(ValueError) as wb:  # the same words as the API and the CLI
            coordasm_wb.make_assembly(self.ball, TETRA, teeth_per_pair=13)
        import core  # the checkout's, on the path once make_assembly asked env for it

        with self.assertRaises(core.InputError) as api:
            core.design("box", parts=3, teeth_per_pair=13)
        self.assertEqual(str(wb.exception), str(api.exception))
        asm = coordasm_wb.make_assembly(self.ball, PLANAR, name="OldFile", recompute=False, max_faces=2)
        try:
            self.assertEqual(asm.TeethPerPair, 2)  # the deprecated keyword still works
            asm.removeProperty("TeethPerPair")  # as if saved by schema 1, before the rename
            asm.addProperty("App::PropertyInteger", "MaxFaces", "Design", "old name")
            asm.MaxFaces = 5
            properties.ensure_assembly_properties(asm)  # what onDocumentRestored runs
            self.assertEqual(asm.TeethPerPair, 5)
            self.assertNotIn("MaxFaces", asm.PropertiesList)
        finally:
            self.doc.removeObject(asm.Name)

    def test_undo_redo(self):
        names = {o.Name for o in self.doc.Objects}
        asm = coordasm_wb.make_assembly(self.ball, PLANAR, name="UndoMe")  # designs: creates 3 parts
        created = {o.Name for o in self.doc.Objects} - names
        self.assertEqual(len(created), 4, created)
        self.doc.undo()  # one step: the feature and its parts
        self.assertEqual({o.Name for o in self.doc.Objects}, names)
        self.doc.redo()
        self.assertEqual({o.Name for o in self.doc.Objects} - names, created)
        kids = [k.Name for k in parts_of(asm)]
        self.assertEqual(len(kids), 3)
        self.doc.removeObject(asm.Name)  # the object deletes its parts (no view provider headless)
        self.assertEqual({o.Name for o in self.doc.Objects}, names, kids)

    def test_save_reopen_and_migrate(self):
        asm = self.asm
        path = os.path.join(self.tmp, "saved.FCStd")
        vols = [k.Shape.Volume for k in parts_of(asm)]
        asm.removeProperty("Fillet")  # as if saved by an older version without this property
        self.doc.saveCopy(path)
        keep = os.environ.get("COORDASM_KEEP_HEADLESS_FILE")  # the GUI test opens this headless-saved file
        if keep:
            shutil.copyfile(path, keep)
        asm.Proxy.onDocumentRestored(asm)  # migrate the live object back
        self.assertIn("Fillet", asm.PropertiesList)
        doc2 = App.openDocument(path)
        try:
            a2 = doc2.getObject(asm.Name)
            self.assertEqual(a2.Proxy.Type, TYPE)
            self.assertIn("Fillet", a2.PropertiesList)  # added by onDocumentRestored
            self.assertEqual(a2.Fillet.Value, 0.0)
            self.assertEqual(a2.Base.Name, "Ball")
            self.assertEqual(len(a2.Directions), 3)
            self.assertEqual(a2.Status, asm.Status)
            self.assertTrue(a2.Valid)
            self.assertEqual(json.loads(a2.Report)["valid"], True)
            self.assertEqual([round(k.Shape.Volume, 6) for k in parts_of(a2)], [round(v, 6) for v in vols])
            for k2, k in zip(parts_of(a2), parts_of(asm)):  # colours are stored with 8 bits per channel
                for a, b in zip(k2.CoordAsmColor[:3], k.CoordAsmColor[:3]):
                    self.assertAlmostEqual(a, b, delta=1.0 / 255)
            # a reopened feature still recomputes (its proxy state came back)
            p2 = doc2.getObject(self.asm.Name)
            p2.Clearance = 0.2
            doc2.recompute()
            self.assertNotIn("Invalid", p2.State, p2.Status)
            self.assertTrue(p2.Valid, p2.Status)
            self.assertEqual(len(parts_of(p2)), 3)
            self.assertLess(sum(k.Shape.Volume for k in parts_of(p2)), sum(vols) * (1 - 1e-4))  # play removed
            r = coordasm_wb.verify([p2])  # judged with gap = the clearance: mating faces are 0.2 mm apart
            self.assertEqual(r["gap"], 0.2)
            self.assertTrue(r["unique_coordinate_motion"], r["reason"])
        finally:
            App.closeDocument(doc2.Name)

    def test_proxy_state_both_protocols(self):
        p = self.asm.Proxy
        self.assertEqual(p.__getstate__(), p.dumps())
        json.dumps(p.dumps())  # plain data only
        from coordasm_wb.objects.assembly import CoordinateMotionAssembly

        q = CoordinateMotionAssembly.__new__(CoordinateMotionAssembly)
        q.loads(p.dumps())
        self.assertEqual(q.Type, TYPE)

    def test_verify(self):
        r = coordasm_wb.verify([self.asm])
        self.assertTrue(r["unique_coordinate_motion"], r["reason"])
        self.assertTrue(r["matches_directions"])
        classes = {c for row in r["face_classes"].values() for c in row}
        self.assertIn("sliding", classes)
        self.assertIn("separating", classes)
        self.assertNotIn("blocking", classes)
        self.assertEqual(r["objects"], [k.Name for k in parts_of(self.asm)])

    def test_stability(self):
        # stacked boxes held at the bottom: the upper box rests on the lower, no friction needed; tipped by
        # 20 degrees it needs mu = tan(20) (hand answer), and the loaded faces get force colours
        a = self.doc.addObject("Part::Box", "Base")
        b = self.doc.addObject("Part::Box", "Top")
        b.Placement.Base.z = 10
        a.recompute()
        b.recompute()
        try:
            level = coordasm_wb.stability([a, b], directions=[(0, 0, 0), (0, 0, 1)])
            self.assertTrue(level["holds"])
            self.assertEqual(level["min_friction"], 0.0)
            tipped = coordasm_wb.stability(
                [a, b],
                up=(math.sin(math.radians(20)), 0, math.cos(math.radians(20))),
                directions=[(0, 0, 0), (0, 0, 1)],
            )
            self.assertAlmostEqual(
                tipped["min_friction"], math.tan(math.radians(20)), delta=0.01 * math.tan(math.radians(20))
            )
            loaded = [f for row in tipped["face_forces"].values() for f in row if f > 0]
            self.assertEqual(len(loaded), 2)  # the top face of Base and the bottom face of Top
        finally:
            self.doc.removeObject(a.Name)
            self.doc.removeObject(b.Name)

    def test_verify_stacked_boxes_is_not_unique(self):
        a = self.doc.addObject("Part::Box", "Lower")
        b = self.doc.addObject("Part::Box", "Upper")
        b.Placement.Base.z = 10
        a.recompute()
        b.recompute()
        try:
            r = coordasm_wb.verify([a, b])
            self.assertFalse(r["unique_coordinate_motion"])
            self.assertTrue(r["reason"])
            self.assertEqual(r["face_classes"]["Lower"].count("separating"), 1)
            with self.assertRaises(ValueError):
                coordasm_wb.verify([a])
        finally:
            self.doc.removeObject(a.Name)
            self.doc.removeObject(b.Name)

    def test_explode(self):
        kids = parts_of(self.asm)
        centres = [k.Shape.BoundBox.Center for k in kids]
        dist = coordasm_wb.explode(self.asm, 1.0, distance=30.0)
        self.assertEqual(dist, 30.0)
        try:
            for k, c, d in zip(kids, centres, self.asm.Directions):
                moved = k.Shape.BoundBox.Center - c
                self.assertAlmostEqual(moved.Length, 30.0, places=6)
                self.assertAlmostEqual(moved.normalize().dot(App.Vector(d).normalize()), 1.0, places=9)
        finally:
            coordasm_wb.explode(self.asm, 0.0)
        for k, c in zip(kids, centres):
            self.assertLess((k.Shape.BoundBox.Center - c).Length, 1e-9)
        self.assertFalse([o.Name for o in self.doc.Objects if "Touched" in o.State])

    def test_held_part_stays_put(self):
        """(0, 0, 0) holds a part: make_assembly accepts it, the Report marks it, Animate leaves it in place."""
        doc = App.newDocument("CoordAsmHeld")  # its own document: the shared one's undo stack stays as it was
        try:
            box = doc.addObject("Part::Box", "HeldBox")
            box.Length, box.Width, box.Height = 80, 60, 50
            box.recompute()
            asm = coordasm_wb.make_assembly(box, [(0, 0, 0), (1, 0, 0), (0, 1, 0)], name="Held")
            self.assert_valid_design(asm, 3, box.Shape.Volume)
            self.assertEqual([p["held"] for p in json.loads(asm.Report)["parts"]], [True, False, False])
            kids = parts_of(asm)
            self.assertEqual(kids[0].CoordAsmDirection.Length, 0.0)
            centres = [k.Shape.BoundBox.Center for k in kids]
            coordasm_wb.explode(asm, 1.0, distance=30.0)
            moved = [k.Shape.BoundBox.Center - c for k, c in zip(kids, centres)]
            coordasm_wb.explode(asm, 0.0)
            self.assertLess(moved[0].Length, 1e-9)
            for m, d in zip(moved[1:], ((1, 0, 0), (0, 1, 0))):
                self.assertLess((m - App.Vector(*d) * 30.0).Length, 1e-6)
        finally:
            App.closeDocument(doc.Name)

    def test_cnc3_process(self):
        """Process cnc3 from the feature's properties: a machining record per part; MaxSetups 1 refuses with
        the part and its count; a file without the new properties gets them (default process) on load."""
        doc = App.newDocument("CoordAsmCnc3")  # its own document: the shared one's undo stack stays as it was
        try:
            box = doc.addObject("Part::Box", "CncBox")
            box.Length, box.Width, box.Height = 80, 60, 50
            box.recompute()
            asm = coordasm_wb.make_assembly(box, PLANAR, process="cnc3", tool_radius=3.0, name="Cnc")
            self.assert_valid_design(asm, 3, box.Shape.Volume)
            report = json.loads(asm.Report)
            self.assertEqual(report["inputs"]["process"]["tool_radius"], 3.0)
            for p in report["parts"]:
                self.assertEqual(len(p["machining"]["setups"]), 2)  # two interface normals per part
                self.assertTrue(p["machining"]["check_ok"])
            asm.MaxSetups = 1  # a property change recomputes with it
            doc.recompute()
            self.assertFalse(asm.Valid)
            self.assertIn("distinct interface normals", asm.Status)
            self.assertIn("MaxSetups 1", asm.Status)  # the property, not the CLI flag
            for name in ("Process", "ToolRadius", "MaxSetups"):
                asm.removeProperty(name)  # as if saved before the fabrication properties existed
            asm.Proxy.onDocumentRestored(asm)
            self.assertEqual((asm.Process, asm.ToolRadius.Value, asm.MaxSetups), ("default", 3.0, 3))
            with self.assertRaises(ValueError):
                coordasm_wb.make_assembly(box, PLANAR, process="cnc5", recompute=False)
        finally:
            App.closeDocument(doc.Name)

    def test_export_and_reimport(self):
        import build123d as bd
        import Import
        import Mesh

        step = coordasm_wb.export_step(self.asm, os.path.join(self.tmp, "asm.step"))
        kids = parts_of(self.asm)
        # names and colours, read back with build123d
        back = bd.import_step(step)
        leaves = [c for c in back.children] if back.children else [back]
        # (build123d's reader turns spaces in STEP product names into underscores; the file has the spaces)
        self.assertEqual(sorted(c.label for c in leaves), sorted(k.Label.replace(" ", "_") for k in kids))
        colours = {c.label: tuple(c.color)[:3] for c in leaves}
        for k in kids:
            for a, b in zip(colours[k.Label.replace(" ", "_")], k.CoordAsmColor[:3]):
                self.assertAlmostEqual(a, b, delta=1.5 / 255)
        # and with FreeCAD's importer (merge=False: the default merge crashes freecadcmd 0.20)
        doc3 = App.newDocument("Reimport")
        try:
            Import.insert(step, doc3.Name, merge=False)
            solids = [
                o
                for o in doc3.Objects
                if o.isDerivedFrom("Part::Feature") and o.Shape.Solids and len(o.Shape.Solids) == 1
            ]
            self.assertEqual(len(solids), 3)
            self.assertAlmostEqual(sum(o.Shape.Volume for o in solids) / self.ball.Shape.Volume, 1.0, delta=1e-5)
            self.assertTrue({k.Label for k in kids} <= {o.Label for o in doc3.Objects})
        finally:
            App.closeDocument(doc3.Name)
        iges = coordasm_wb.export_iges(self.asm, os.path.join(self.tmp, "asm.iges"))
        shape = Part.read(iges)
        self.assertEqual(len(shape.Solids), 3)
        stl = coordasm_wb.export_stl(self.asm, os.path.join(self.tmp, "asm.stl"))
        self.assertEqual(len(stl), 1)
        m = Mesh.read(stl[0])
        self.assertGreater(m.CountFacets, 100)
        per_part = coordasm_wb.export_stl(self.asm, os.path.join(self.tmp, "part.stl"), per_part=True)
        self.assertEqual(len(per_part), 3)
        vols = [Mesh.read(p).Volume for p in per_part]
        for v, k in zip(vols, kids):
            self.assertAlmostEqual(v / k.Shape.Volume, 1.0, delta=0.02)
        with self.assertRaises(ValueError):
            coordasm_wb.export_step(self.asm, os.path.join(self.tmp, "asm.txt"))
        # File > Export entry registered by Init.py
        self.assertIn("coordasm_wb.export_io", App.getExportType()["step"])
        from coordasm_wb import export_io

        via_menu = export_io.export([self.asm], os.path.join(self.tmp, "menu.step"))
        self.assertEqual(len(bd.import_step(via_menu).children), 3)


class TestBases(Timed):
    """PartDesign bodies and meshes are accepted as bases."""

    def setUp(self):
        super().setUp()
        self.doc = App.newDocument("CoordAsmBases")

    def tearDown(self):
        App.closeDocument(self.doc.Name)
        super().tearDown()

    def test_partdesign_body_base(self):
        from coordasm_wb import bridge

        body = self.doc.addObject("PartDesign::Body", "Body")
        box = self.doc.addObject("PartDesign::AdditiveBox", "Box")
        body.addObject(box)
        box.Length, box.Width, box.Height = 30, 20, 10
        self.doc.recompute()
        solid = bridge.base_solid_of(body)
        self.assertAlmostEqual(solid.volume, 6000.0, places=6)

    def test_mesh_base(self):
        import Mesh
        import MeshPart

        ball = Part.makeSphere(RADIUS)
        mesh = MeshPart.meshFromShape(Shape=ball, LinearDeflection=4.0, AngularDeflection=0.8)  # 130 triangles
        mobj = self.doc.addObject("Mesh::Feature", "BallMesh")
        mobj.Mesh = mesh
        self.doc.recompute()
        asm = coordasm_wb.make_assembly(mobj, preset="Planar 3")
        self.assertNotIn("Invalid", asm.State, asm.Status)
        self.assertTrue(asm.Valid, asm.Status)
        kids = parts_of(asm)
        self.assertEqual(len(kids), 3)
        self.assertAlmostEqual(sum(k.Shape.Volume for k in kids) / mesh.Volume, 1.0, delta=0.01)
        self.assertIsInstance(Mesh.Mesh, type)


if __name__ == "__main__":
    unittest.main()
