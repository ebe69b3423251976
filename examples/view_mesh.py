"""Draw a mesh file (OBJ, PLY, STL, glTF / GLB, anything trimesh reads) with an orbiting camera.

    python -m examples.view_mesh PATH [--frames N] [--size WxH] [--out DIR] [--device URL] [--window]

The file is read with trimesh (the optional extra: ``pip install rcsdk[mesh]``). Every mesh
of the file (a glTF scene's nodes with their transforms applied) becomes static geometry
drawn with ``rcDrawElements``: vertex normals where the file has them (else the API's flat
normals), texture coordinates where it has them, one rc material per mesh material (its
diffuse, ambient and specular colours; its image, if any, as a diffuse texture) and, for
meshes coloured per face or per vertex instead, one material per distinct face colour.
The camera circles the bounding sphere of the whole file at ELEVATION degrees above its
centre, ORBIT_STEP degrees further each frame, at a distance at which the sphere fills the
view; a light sits just above the eye and moves with it. Frames go to
``<out>/view_mesh_<frame>.png`` (the RCFramework options).
"""
from __future__ import annotations

import argparse
import math
import os

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

FOVY = 40.0          # vertical field of view, degrees
ELEVATION = 20.0     # camera above the centre, degrees
ORBIT_STEP = 30.0    # camera azimuth step per frame, degrees
FILL = 1.15          # distance margin: the bounding sphere's silhouette spans 1/FILL of the view
BACKGROUND = (0.08, 0.09, 0.12)
LIGHT_AMBIENT = (0.3, 0.3, 0.3)
LIGHT_DIFFUSE = (0.8, 0.8, 0.8)
MAX_MATERIALS = 511  # names 1..511 (0 is the default material)
MISSING_TRIMESH = ("examples.view_mesh reads mesh files with trimesh, which is not installed: "
                   "pip install 'rcsdk[mesh]' (or pip install trimesh)")


class MeshFileError(ValueError):
    """A file trimesh cannot read or that holds no triangle mesh."""


class Part:
    """One drawable piece: float32 positions (N, 3), uint32 triangles (M, 3), optional
    normals (N, 3) and texture coordinates (N, 2), and its material."""

    def __init__(self, vertices, faces, normals=None, uv=None, colour=(0.8, 0.8, 0.8),
                 ambient=None, specular=(0.0, 0.0, 0.0), shininess=0.0, image=None) -> None:
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float32)
        self.faces = np.ascontiguousarray(faces, dtype=np.uint32)
        self.normals = None if normals is None else np.ascontiguousarray(normals, dtype=np.float32)
        self.uv = None if uv is None else np.ascontiguousarray(uv, dtype=np.float32)
        self.colour = tuple(float(c) for c in colour[:3])
        self.ambient = self.colour if ambient is None else tuple(float(c) for c in ambient[:3])
        self.specular = tuple(float(c) for c in specular[:3])
        self.shininess = float(shininess)
        self.image = image  # (H, W, 3 or 4) uint8, row 0 at the top, or None


def _import_trimesh():
    try:
        import trimesh
    except ImportError as e:
        raise SystemExit(MISSING_TRIMESH) from e
    return trimesh


def _rgb(c) -> tuple[float, float, float]:
    """trimesh's uint8 RGB(A) colour as three floats in 0..1."""
    return tuple(float(v) / 255.0 for v in np.asarray(c, dtype=np.uint8).ravel()[:3])


def _material_part(trimesh, material, uv) -> dict:
    """Colours and image of a trimesh material: a SimpleMaterial (OBJ's MTL: Kd, Ka, Ks, Ns,
    map_Kd) or a PBRMaterial (glTF: base colour factor and texture)."""
    out = {}
    if isinstance(material, trimesh.visual.material.PBRMaterial):
        if material.baseColorFactor is not None:
            out["colour"] = _rgb(material.baseColorFactor)
        image = material.baseColorTexture
    else:
        for key, attr in (("colour", "diffuse"), ("ambient", "ambient")):
            value = getattr(material, attr, None)
            if value is not None:
                out[key] = _rgb(value)
        glossiness = getattr(material, "glossiness", None)
        if material.specular is not None and glossiness is not None and glossiness > 1:
            out["specular"] = _rgb(material.specular)  # trimesh's default exponent is 1
            out["shininess"] = float(glossiness)
        image = getattr(material, "image", None)
    if image is not None and uv is not None:
        out["image"] = np.asarray(image.convert("RGBA" if "A" in image.mode else "RGB"))
    return out


def _placed(trimesh, loaded) -> list:
    """(mesh, 4x4 transform) of every triangle mesh of what trimesh.load returned."""
    if not isinstance(loaded, trimesh.Scene):
        return [(loaded, np.eye(4))]
    out = []
    for node in loaded.graph.nodes_geometry:
        transform, name = loaded.graph[node]
        out.append((loaded.geometry[name], np.asarray(transform, dtype=np.float64)))
    return out


def _face_colour_parts(vertices, faces, normals, colours) -> list[Part]:
    """One part per distinct face colour (colours quantised until they fit the materials)."""
    rgb = np.asarray(colours, dtype=np.uint8)[:, :3]
    for shift in range(8):
        q = (rgb >> shift) << shift
        keys, inverse = np.unique(q, axis=0, return_inverse=True)
        if len(keys) <= MAX_MATERIALS:
            break
    return [Part(vertices, faces[inverse.ravel() == k], normals, colour=_rgb(keys[k]))
            for k in range(len(keys))]


def load_parts(path: str) -> list[Part]:
    """The triangle meshes of ``path`` as Parts (transforms of a scene applied)."""
    trimesh = _import_trimesh()
    if not os.path.isfile(path):
        raise MeshFileError(f"{path}: no such file")
    try:
        loaded = trimesh.load(path)
    except Exception as e:  # trimesh raises many kinds for a file it cannot parse
        raise MeshFileError(f"{path}: trimesh cannot read it ({type(e).__name__}: {e})") from e
    parts = []
    for mesh, m in _placed(trimesh, loaded):
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            continue
        vertices = np.asarray(mesh.vertices, dtype=np.float64) @ m[:3, :3].T + m[:3, 3]
        # normals the file gave (trimesh keeps them in its cache; computing them would
        # smooth the edges of a faceted mesh, so without them the API's flat normals serve)
        normals = None
        if "vertex_normals" in mesh._cache:
            normals = np.asarray(mesh.vertex_normals) @ np.linalg.inv(m[:3, :3])
        visual = mesh.visual
        if visual.kind == "texture":
            uv = getattr(visual, "uv", None)
            uv = None if uv is None or len(uv) != len(vertices) else np.asarray(uv)
            parts.append(Part(vertices, mesh.faces, normals, uv,
                              **_material_part(trimesh, visual.material, uv)))
        elif visual.kind in ("face", "vertex"):
            parts += _face_colour_parts(vertices, mesh.faces, normals, visual.face_colors)
        else:
            parts.append(Part(vertices, mesh.faces, normals))
    parts = [p for p in parts if len(p.faces)]
    if not parts:
        raise MeshFileError(f"{path}: no triangle mesh in it ({type(loaded).__name__})")
    if len(parts) > MAX_MATERIALS:
        raise MeshFileError(f"{path}: {len(parts)} materials, the device holds {MAX_MATERIALS}")
    return parts


def bounding_sphere(parts: list[Part]) -> tuple[np.ndarray, float]:
    """Centre of the bounds of every part and the radius of the sphere around that box."""
    lo = np.min([p.vertices[np.unique(p.faces)].min(axis=0) for p in parts], axis=0)
    hi = np.max([p.vertices[np.unique(p.faces)].max(axis=0) for p in parts], axis=0)
    centre = (lo + hi) / 2.0
    radius = float(np.linalg.norm(hi - lo)) / 2.0
    return centre.astype(np.float64), max(radius, 1e-6)


def orbit_eye(centre: np.ndarray, radius: float, frame: int, aspect: float) -> np.ndarray:
    """The eye of ``frame``: on a circle around ``centre`` far enough for the sphere to fit."""
    half = math.radians(FOVY) / 2.0
    half = min(half, math.atan(math.tan(half) * aspect))  # the narrower side of the view
    distance = FILL * radius / math.sin(half)
    az, el = math.radians(ORBIT_STEP * frame), math.radians(ELEVATION)
    return centre + distance * np.array([math.cos(el) * math.sin(az), math.sin(el),
                                         math.cos(el) * math.cos(az)])


def _texture_size(n: int) -> int:
    """The power of two in 16..1024 nearest to n (the device's texture sides)."""
    return int(min(1024, max(16, 2 ** round(math.log2(max(n, 1))))))


def _upload_texture(image: np.ndarray) -> int:
    """A texture object holding ``image`` resized to power-of-two sides, bottom row first."""
    from PIL import Image
    h, w = image.shape[:2]
    size = (_texture_size(w), _texture_size(h))
    if size != (w, h):
        image = np.asarray(Image.fromarray(image).resize(size, Image.BILINEAR))
    fmt = RC_RGBA if image.shape[2] == 4 else RC_RGB
    rows = np.ascontiguousarray(image[::-1])  # t = 0 (the image's bottom) is the first row
    (name,) = rcGenTextures(1)
    rcBindTexture(RC_TEXTURE_2D, name)
    rcTexImage2D(RC_TEXTURE_2D, 0, fmt, size[0], size[1], 0, fmt, RC_UNSIGNED_BYTE, rows)
    return name


class ViewMesh(RCFramework):
    """The mesh of ``path`` as static geometry; the camera and its light orbit it."""

    title = "rcsdk - view_mesh"
    width, height = 800, 480
    name = "view_mesh"
    path: str | None = None

    def __init__(self, path: str | None = None, **kwargs) -> None:
        super().__init__(**kwargs)
        if path is not None:
            self.path = path
        if self.path is None:
            raise ValueError("ViewMesh needs the path of a mesh file")
        self.parts = load_parts(self.path)
        self.centre, self.radius = bounding_sphere(self.parts)
        self.title = f"view_mesh - {os.path.basename(self.path)}"

    def on_initialize(self) -> bool:
        w, h = self.Width(), self.Height()
        rcViewport(0, 0, w, h)
        rcClearColor(*BACKGROUND, 1.0)
        rcuPerspective(FOVY, w / h, self.radius * 0.1, self.radius * 100)
        rcEnable(RC_LIGHTING)
        rcEnable(RC_LIGHT0)
        rcLightfv(RC_LIGHT0, RC_AMBIENT, [*LIGHT_AMBIENT, 1.0])
        rcLightfv(RC_LIGHT0, RC_DIFFUSE, [*LIGHT_DIFFUSE, 1.0])
        rcLightfv(RC_LIGHT0, RC_SPECULAR, [1.0, 1.0, 1.0, 1.0])
        names = rcGenMaterials(len(self.parts))  # copies of material 0: untextured
        rcSceneAllInit()
        rcStaticSceneBegin()
        for name, part in zip(names, self.parts, strict=True):
            rcBindMaterial(name)
            rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT, [*part.ambient, 1.0])
            rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, [*part.colour, 1.0])
            rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, [*part.specular, 1.0])
            if part.shininess > 0:
                rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, part.shininess)
                rcMaterialf(RC_FRONT_AND_BACK, RC_SPECULAR_LEVEL, 1.0)
            if part.image is not None:
                _upload_texture(part.image)
                rcEnable(RC_TEXTURE_2D)
            self._draw(part)
        rcStaticSceneEnd()
        rcBindMaterial(0)
        return True

    @staticmethod
    def _draw(part: Part) -> None:
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, part.vertices)
        for array, data, point in ((RC_NORMAL_ARRAY, part.normals,
                                    lambda a: rcNormalPointer(RC_FLOAT, 0, a)),
                                   (RC_TEXTURE_COORD_ARRAY, part.uv,
                                    lambda a: rcTexCoordPointer(2, RC_FLOAT, 0, a))):
            if data is None:
                rcDisableClientState(array)
            else:
                rcEnableClientState(array)
                point(data)
        rcDrawElements(RC_TRIANGLES, part.faces.size, RC_UNSIGNED_INT, part.faces)
        for array in (RC_VERTEX_ARRAY, RC_NORMAL_ARRAY, RC_TEXTURE_COORD_ARRAY):
            rcDisableClientState(array)

    def on_draw(self) -> bool:
        eye = orbit_eye(self.centre, self.radius, self.frame_index, self.Width() / self.Height())
        rcuLookAt(*eye, *self.centre, 0, 1, 0)
        light = eye + np.array([0.0, 0.25 * self.radius, 0.0])
        rcLightfv(RC_LIGHT0, RC_POSITION, [*light, 1.0])
        return True

    @classmethod
    def arg_parser(cls) -> argparse.ArgumentParser:
        p = super().arg_parser()
        p.add_argument("path", help="the mesh file (OBJ, PLY, STL, glTF/GLB, ...)")
        return p

    @classmethod
    def main(cls, argv: list[str] | None = None):
        """The framework's command line with the mesh's path as its one positional argument."""
        a = cls.arg_parser().parse_args(argv)
        bound = type(cls.__name__, (cls,), {"path": a.path, "__module__": cls.__module__})
        try:
            return super(ViewMesh, bound).main(argv)
        except MeshFileError as e:
            raise SystemExit(str(e)) from e


if __name__ == "__main__":
    ViewMesh.main()
