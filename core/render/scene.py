"""A small headless VTK scene: shaded triangle meshes, outlines, arrows, polygons, text; PNG out.

Uses VTK's EGL render window (no X display needed); falls back to VTK's default off-screen window.
"""

from __future__ import annotations

import os

import numpy as np
import vtkmodules.vtkInteractionStyle  # noqa: F401  (registers default factories)
import vtkmodules.vtkRenderingFreeType  # noqa: F401  (text rendering)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (OpenGL back end)
from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkCommonTransforms import vtkTransform
from vtkmodules.vtkFiltersCore import vtkCleanPolyData, vtkFeatureEdges, vtkPolyDataNormals, vtkTriangleFilter
from vtkmodules.vtkFiltersGeneral import vtkTransformPolyDataFilter
from vtkmodules.vtkFiltersSources import vtkArrowSource
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkLight,
    vtkPolyDataMapper,
    vtkRenderer,
    vtkTextActor,
    vtkWindowToImageFilter,
)

from core.geometry.tessellation import PartMesh

# Viewing direction (from the scene centre towards the camera) and up vector: a 3/4 view from the front.
DEFAULT_VIEW = (0.9, -1.25, 0.75)
DEFAULT_UP = (0.0, 0.0, 1.0)


def _render_window():
    try:
        from vtkmodules.vtkRenderingOpenGL2 import vtkEGLRenderWindow

        win = vtkEGLRenderWindow()
    except ImportError:  # VTK built without EGL: use its default window, off screen
        from vtkmodules.vtkRenderingCore import vtkRenderWindow

        win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    return win


def _polydata(vertices: np.ndarray, triangles: np.ndarray) -> vtkPolyData:
    pts = vtkPoints()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(vertices, dtype=float), deep=True))
    n = len(triangles)
    cells = np.hstack([np.full((n, 1), 3, dtype=np.int64), triangles.astype(np.int64)]).ravel()
    arr = vtkCellArray()
    arr.ImportLegacyFormat(numpy_to_vtkIdTypeArray(cells, deep=True))
    poly = vtkPolyData()
    poly.SetPoints(pts)
    poly.SetPolys(arr)
    return poly


class Scene:
    """Collects actors, frames the camera on everything added, and writes a PNG."""

    def __init__(self, width: int = 900, height: int = 700, background=(1.0, 1.0, 1.0)):
        self.width, self.height = int(width), int(height)
        self.renderer = vtkRenderer()
        self.renderer.SetBackground(*background)
        self.renderer.SetUseDepthPeeling(1)
        self.renderer.SetMaximumNumberOfPeels(8)
        self.renderer.UseFXAAOn()
        self.renderer.AutomaticLightCreationOff()
        self._bounds_pts: list[np.ndarray] = []
        self._overlays: list[vtkTextActor] = []
        self._framed = False

    # --- content -------------------------------------------------------------------------------
    def add_mesh(
        self, mesh: PartMesh, opacity: float = 1.0, outline: bool = True, color=None, on_top: bool = False
    ) -> None:
        """A shaded triangle mesh with its sharp and boundary edges; `on_top` wins over coplanar faces."""
        poly = _polydata(mesh.vertices, mesh.triangles)
        clean = vtkCleanPolyData()  # weld the per-face vertices so normals and outlines see one surface
        clean.SetInputData(poly)
        clean.SetTolerance(1e-7)
        normals = vtkPolyDataNormals()
        normals.SetInputConnection(clean.GetOutputPort())
        normals.SetFeatureAngle(35.0)
        normals.SplittingOn()
        normals.ConsistencyOn()
        normals.AutoOrientNormalsOff()
        mapper = vtkPolyDataMapper()
        mapper.SetInputConnection(normals.GetOutputPort())
        mapper.SetResolveCoincidentTopologyToPolygonOffset()
        if on_top:
            mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-2.0, -2.0)
        actor = vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetColor(*(color or mesh.color))
        prop.SetOpacity(opacity)
        prop.SetAmbient(0.45 if on_top else 0.22)
        prop.SetDiffuse(0.6 if on_top else 0.78)
        prop.SetSpecular(0.12)
        prop.SetSpecularPower(25.0)
        self.renderer.AddActor(actor)
        if outline:
            edges = vtkFeatureEdges()
            edges.SetInputConnection(clean.GetOutputPort())
            edges.BoundaryEdgesOn()
            edges.FeatureEdgesOn()
            edges.SetFeatureAngle(35.0)
            edges.NonManifoldEdgesOff()
            edges.ManifoldEdgesOff()
            emap = vtkPolyDataMapper()
            emap.SetInputConnection(edges.GetOutputPort())
            emap.ScalarVisibilityOff()
            emap.SetResolveCoincidentTopologyToPolygonOffset()
            eact = vtkActor()
            eact.SetMapper(emap)
            eact.GetProperty().SetColor(0.12, 0.12, 0.12)
            eact.GetProperty().SetLineWidth(1.2)
            eact.GetProperty().SetOpacity(min(1.0, opacity + 0.3))
            eact.GetProperty().LightingOff()
            self.renderer.AddActor(eact)
        step = max(1, len(mesh.vertices) // 4000)  # enough points to frame the silhouette tightly
        self._bounds_pts.append(mesh.vertices[::step])

    def add_arrow(
        self, start, vector, color, shaft_radius: float = 0.035, tip_radius: float = 0.09, tip_length: float = 0.28
    ) -> None:
        """Arrow from `start` along `vector` (mm); radii relative to its length."""
        start = np.asarray(start, float)
        vec = np.asarray(vector, float)
        length = float(np.linalg.norm(vec))
        if length == 0.0:
            return
        src = vtkArrowSource()
        src.SetShaftResolution(24)
        src.SetTipResolution(32)
        src.SetShaftRadius(shaft_radius)
        src.SetTipRadius(tip_radius)
        src.SetTipLength(tip_length)
        x = vec / length  # the arrow source points along +x: build the rotation x -> vec
        helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        y = np.cross(helper, x)
        y /= np.linalg.norm(y)
        z = np.cross(x, y)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x * length, y * length, z * length, start
        tr = vtkTransform()
        tr.SetMatrix(m.ravel().tolist())
        tf = vtkTransformPolyDataFilter()
        tf.SetTransform(tr)
        tf.SetInputConnection(src.GetOutputPort())
        mapper = vtkPolyDataMapper()
        mapper.SetInputConnection(tf.GetOutputPort())
        actor = vtkActor()
        actor.SetMapper(mapper)
        actor.GetProperty().SetColor(*color)
        actor.GetProperty().SetAmbient(0.3)
        self.renderer.AddActor(actor)
        self._bounds_pts.append(np.vstack([start, start + vec]))

    def add_polygon(self, points, color, opacity: float = 1.0, outline_color=(0.05, 0.05, 0.05)) -> None:
        """A planar polygon (n, 3) in mm, filled (non-convex allowed) with a dark outline."""
        p = np.asarray(points, float).reshape(-1, 3)
        if len(p) < 3:
            return
        n = len(p)
        cells = np.concatenate([[n], np.arange(n)]).astype(np.int64)
        pts = vtkPoints()
        pts.SetData(numpy_to_vtk(np.ascontiguousarray(p), deep=True))
        polys = vtkCellArray()
        polys.ImportLegacyFormat(numpy_to_vtkIdTypeArray(cells, deep=True))
        poly = vtkPolyData()
        poly.SetPoints(pts)
        poly.SetPolys(polys)
        tri = vtkTriangleFilter()
        tri.SetInputData(poly)
        mapper = vtkPolyDataMapper()
        mapper.SetInputConnection(tri.GetOutputPort())
        mapper.SetResolveCoincidentTopologyToPolygonOffset()
        mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-2.0, -2.0)
        actor = vtkActor()
        actor.SetMapper(mapper)
        actor.GetProperty().SetColor(*color)
        actor.GetProperty().SetOpacity(opacity)
        actor.GetProperty().SetAmbient(0.45)
        actor.GetProperty().SetDiffuse(0.6)
        actor.GetProperty().BackfaceCullingOff()
        self.renderer.AddActor(actor)
        loop = np.concatenate([np.arange(n), [0]]).astype(np.int64)
        lines = vtkCellArray()
        lines.ImportLegacyFormat(numpy_to_vtkIdTypeArray(np.concatenate([[n + 1], loop]).astype(np.int64), deep=True))
        lp = vtkPolyData()
        lp.SetPoints(pts)
        lp.SetLines(lines)
        lmap = vtkPolyDataMapper()
        lmap.SetInputData(lp)
        lmap.SetResolveCoincidentTopologyToPolygonOffset()
        lact = vtkActor()
        lact.SetMapper(lmap)
        lact.GetProperty().SetColor(*outline_color)
        lact.GetProperty().SetLineWidth(1.5)
        lact.GetProperty().LightingOff()
        self.renderer.AddActor(lact)
        self._bounds_pts.append(np.vstack([p.min(0), p.max(0)]))

    def add_text(self, text: str, x: int, y: int, size: int = 20, color=(0.1, 0.1, 0.1), bold: bool = False) -> None:
        """Text in pixels from the lower-left corner."""
        ta = vtkTextActor()
        ta.SetInput(text)
        ta.SetDisplayPosition(int(x), int(y))
        tp = ta.GetTextProperty()
        tp.SetFontSize(int(size))
        tp.SetColor(*color)
        tp.SetBold(bool(bold))
        tp.SetFontFamilyToArial()
        self.renderer.AddViewProp(ta)
        self._overlays.append(ta)

    # --- camera and output ---------------------------------------------------------------------
    def content_points(self) -> np.ndarray:
        """Points (n, 3) that outline everything added (mesh vertices, arrow ends, polygon corners)."""
        return np.vstack(self._bounds_pts)

    def frame(self, points=None, view=DEFAULT_VIEW, up=DEFAULT_UP, margin: float = 1.1) -> None:
        """Parallel projection from `view` fitting `points` (n, 3) (default: all content) tightly on screen."""
        pts = self.content_points() if points is None else np.asarray(points, float).reshape(-1, 3)
        b = np.vstack([pts.min(0), pts.max(0)])
        d = np.asarray(view, float)
        d /= np.linalg.norm(d)
        upv = np.asarray(up, float)
        upv = upv - d * (upv @ d)
        upv /= np.linalg.norm(upv)
        right = np.cross(-d, upv)  # the camera looks along -d: this is screen right
        sx, sy, sz = pts @ right, pts @ upv, pts @ d
        # centre of the projected extents, placed at the middle depth
        centre = (
            right * 0.5 * (sx.min() + sx.max()) + upv * 0.5 * (sy.min() + sy.max()) + d * 0.5 * (sz.min() + sz.max())
        )
        half_w = 0.5 * (sx.max() - sx.min()) + 1e-9
        half_h = 0.5 * (sy.max() - sy.min()) + 1e-9
        aspect = self.width / self.height
        scale = max(half_h, half_w / aspect) * margin
        radius = float(np.linalg.norm(b[1] - b[0])) + 1e-9
        cam = self.renderer.GetActiveCamera()
        cam.ParallelProjectionOn()
        cam.SetFocalPoint(*centre)
        cam.SetPosition(*(centre + d * 3.0 * radius))
        cam.SetViewUp(*upv)
        cam.SetParallelScale(scale)
        cam.SetClippingRange(0.5 * radius, 6.0 * radius)
        self._lights(centre, d, upv, right, radius)

    def _lights(self, centre, d, upv, right, radius) -> None:
        self._framed = True
        self.renderer.RemoveAllLights()
        # key light above-left of the camera, fill from the right, a weak rim light from behind
        for direction, intensity in (
            (d + 0.3 * upv - 0.45 * right, 0.75),
            (d + 0.1 * upv + 1.0 * right, 0.5),
            (-d + upv, 0.15),
        ):
            light = vtkLight()
            light.SetLightTypeToSceneLight()
            light.SetPositional(False)
            light.SetFocalPoint(*centre)
            light.SetPosition(*(centre + direction / np.linalg.norm(direction) * 4.0 * radius))
            light.SetIntensity(intensity)
            self.renderer.AddLight(light)

    def render_array(self) -> np.ndarray:
        """Render and return the image as (height, width, 3) uint8, top row first."""
        if not self._bounds_pts:
            raise ValueError("empty scene")
        if not self._framed:
            self.frame()
        win = _render_window()
        win.SetSize(self.width, self.height)
        win.SetAlphaBitPlanes(1)
        win.SetMultiSamples(0)  # depth peeling needs it off; FXAA smooths the edges instead
        win.AddRenderer(self.renderer)
        win.Render()
        grab = vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        img = grab.GetOutput()
        w, h, _ = img.GetDimensions()
        arr = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[::-1, :, :3].copy()
        win.RemoveRenderer(self.renderer)
        win.Finalize()
        return arr


def write_png(image: np.ndarray, path) -> str:
    """Write an (h, w, 3) uint8 image; creates the folder. Returns the path."""
    from PIL import Image

    path = os.fspath(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(path, optimize=True)
    return path


def montage(images: list[np.ndarray], columns: int, pad: int = 8, background=255) -> np.ndarray:
    """Tile equal-size images in rows of `columns`."""
    h, w, c = images[0].shape
    rows = (len(images) + columns - 1) // columns
    out = np.full((rows * h + (rows + 1) * pad, columns * w + (columns + 1) * pad, c), background, np.uint8)
    for k, im in enumerate(images):
        r, q = divmod(k, columns)
        y, x = pad + r * (h + pad), pad + q * (w + pad)
        out[y : y + h, x : x + w] = im
    return out
