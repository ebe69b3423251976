"""Reference oracle: Mesa's OpenGL ES 1.1 (software rasteriser), headless.

Tests of rcapi compare against this module, never against a model of GL that
we wrote ourselves. It opens a real OpenGL ES 1.x (common profile) context
through EGL on Mesa's *surfaceless* platform (no X, no Wayland, no /dev/dri),
rendering with llvmpipe (or softpipe) into an EGL pbuffer, or into an
OES_framebuffer_object renderbuffer when no pbuffer config exists.

How it talks to GL: plain ctypes on libEGL.so.1 and libGLESv1_CM.so.1 (the
glvnd loaders of Debian's libegl1/libgles1, backed by libegl-mesa0 and
libgl1-mesa-dri). PyOpenGL is *not* used: its GLES1 module is the raw
auto-generated layer (glGetString returns an opaque GLubyteArray that
segfaults when sliced, glReadPixels wants the 7-argument C signature), and it
needs PYOPENGL_PLATFORM=egl set before the first ``import OpenGL`` anywhere in
the process, which is fragile in a shared pytest process. ctypes with explicit
prototypes is smaller and has no such global state.

Install the system libraries with ``scripts/install_oracle_deps.sh`` (root).

Environment: at import this module sets, only if not already set,
``EGL_PLATFORM=surfaceless`` (used by the eglGetDisplay fallback) and
``LIBGL_ALWAYS_SOFTWARE=1`` (so a machine with a GPU still uses llvmpipe).
The oracle refuses to run on anything but Mesa's software rasteriser.

Public API (all GL enums below are the OpenGL ES 1.1 values as plain ints):

``Gles1Oracle(width, height, target="auto")`` -- context manager; raises
``OracleUnavailable(reason)`` if any step of bringing up the context fails.

``oracle.modelview_after(ops) -> np.ndarray (4, 4) float64``
    Starts from GL_MODELVIEW = identity with stack depth 1, applies ``ops``
    and returns glGetFloatv(GL_MODELVIEW_MATRIX) in math orientation: row-major
    ``M`` such that ``v_out = M @ v_in`` for column vectors (i.e. GL's
    column-major 16 floats, transposed). Ops (angles in degrees):
      ("load_identity",) ("translate", x, y, z) ("rotate", angle, x, y, z)
      ("scale", x, y, z) ("load", m16) ("mult", m16) ("push",) ("pop",)
    ``m16`` is 16 numbers in GL's column-major order (``pack_matrix(M)``
    makes it from a math-orientation 4x4). A GL error raises ``GLError``
    (``.code``, ``.name``, ``.where``), e.g. GL_STACK_UNDERFLOW on a bad pop.

``oracle.projection_after(camera, width=None, height=None) -> (4, 4)``
    GL_PROJECTION_MATRIX after the camera set-up that ``coverage`` does.

``oracle.coverage(draws, camera) -> np.ndarray (H, W) bool``, row 0 = top.
``oracle.render(draws, camera) -> np.ndarray (H, W, 4) uint8``, row 0 = top.
    Lighting, depth test, culling, blending, texturing, fog, dither and
    multisampling off; clear to black; every draw in opaque white; coverage is
    ``red > 127``. Camera dict:
      eye, center, up                     -- look-at (gluLookAt convention)
      and either  fovy (degrees, full vertical angle), near, far
                  [aspect, default width/height]
      or          frustum=(l, r, b, t, n, f)
    GL side: glMatrixMode(GL_PROJECTION); glLoadIdentity(); glFrustumf(...);
    glMultMatrixf(look_at); the look-at lives in the projection, as on the
    RayCore side. Each draw dict:
      mode      GL_TRIANGLES / GL_TRIANGLE_STRIP / GL_TRIANGLE_FAN (any GL
                primitive is passed through; ES has no quads: split them)
      vertices  bytes-like (bytes, bytearray, memoryview, numpy array)
      size      components per vertex (default 3)
      type      GL_BYTE / GL_SHORT / GL_FIXED / GL_FLOAT (default GL_FLOAT)
      stride    bytes between vertices, 0 = tightly packed (default 0)
      count     number of vertices (or indices) to draw
      first     first vertex for glDrawArrays; with indices, the first
                *index* used (offset first*sizeof(index) into ``indices``)
      indices   optional bytes-like -> glDrawElements
      index_type GL_UNSIGNED_BYTE / GL_UNSIGNED_SHORT (default
                GL_UNSIGNED_SHORT)
      modelview optional op list as for modelview_after (default identity)
    Buffer sizes are checked before drawing so GL never reads past them.

Numpy helpers (float64, math orientation): ``look_at``, ``frustum_matrix``,
``camera_frustum``, ``camera_projection``, ``pack_matrix``.
"""

from __future__ import annotations

import ctypes
import math
import os
import threading
from typing import Any, Iterable, Sequence

import numpy as np

os.environ.setdefault("EGL_PLATFORM", "surfaceless")
os.environ.setdefault("LIBGL_ALWAYS_SOFTWARE", "1")

__all__ = [
    "Gles1Oracle", "OracleUnavailable", "GLError",
    "look_at", "frustum_matrix", "camera_frustum", "camera_projection",
    "pack_matrix",
]

# --------------------------------------------------------------------------
# OpenGL ES 1.1 enums (plain ints so callers need no GL import)
# --------------------------------------------------------------------------
GL_NO_ERROR = 0
GL_INVALID_ENUM = 0x0500
GL_INVALID_VALUE = 0x0501
GL_INVALID_OPERATION = 0x0502
GL_STACK_OVERFLOW = 0x0503
GL_STACK_UNDERFLOW = 0x0504
GL_OUT_OF_MEMORY = 0x0505
GL_INVALID_FRAMEBUFFER_OPERATION_OES = 0x0506

GL_POINTS = 0x0000
GL_LINES = 0x0001
GL_LINE_LOOP = 0x0002
GL_LINE_STRIP = 0x0003
GL_TRIANGLES = 0x0004
GL_TRIANGLE_STRIP = 0x0005
GL_TRIANGLE_FAN = 0x0006

GL_BYTE = 0x1400
GL_UNSIGNED_BYTE = 0x1401
GL_SHORT = 0x1402
GL_UNSIGNED_SHORT = 0x1403
GL_UNSIGNED_INT = 0x1405  # indices only with OES_element_index_uint
GL_FLOAT = 0x1406
GL_FIXED = 0x140C

GL_MODELVIEW = 0x1700
GL_PROJECTION = 0x1701
GL_TEXTURE = 0x1702
GL_MATRIX_MODE = 0x0BA0
GL_MODELVIEW_STACK_DEPTH = 0x0BA3
GL_PROJECTION_STACK_DEPTH = 0x0BA4
GL_MODELVIEW_MATRIX = 0x0BA6
GL_PROJECTION_MATRIX = 0x0BA7
GL_MAX_MODELVIEW_STACK_DEPTH = 0x0D36
GL_MAX_PROJECTION_STACK_DEPTH = 0x0D38
GL_VIEWPORT = 0x0BA2

GL_VERTEX_ARRAY = 0x8074
GL_NORMAL_ARRAY = 0x8075
GL_COLOR_ARRAY = 0x8076
GL_TEXTURE_COORD_ARRAY = 0x8078

GL_DEPTH_BUFFER_BIT = 0x0100
GL_STENCIL_BUFFER_BIT = 0x0400
GL_COLOR_BUFFER_BIT = 0x4000

GL_CULL_FACE = 0x0B44
GL_LIGHTING = 0x0B50
GL_FOG = 0x0B60
GL_DEPTH_TEST = 0x0B71
GL_STENCIL_TEST = 0x0B90
GL_NORMALIZE = 0x0BA1
GL_ALPHA_TEST = 0x0BC0
GL_DITHER = 0x0BD0
GL_BLEND = 0x0BE2
GL_COLOR_LOGIC_OP = 0x0BF2
GL_SCISSOR_TEST = 0x0C11
GL_TEXTURE_2D = 0x0DE1
GL_MULTISAMPLE = 0x809D
GL_RESCALE_NORMAL = 0x803A

GL_RGBA = 0x1908
GL_PACK_ALIGNMENT = 0x0D05
GL_UNPACK_ALIGNMENT = 0x0CF5

GL_VENDOR = 0x1F00
GL_RENDERER = 0x1F01
GL_VERSION = 0x1F02
GL_EXTENSIONS = 0x1F03

# OES_framebuffer_object
GL_FRAMEBUFFER_OES = 0x8D40
GL_RENDERBUFFER_OES = 0x8D41
GL_COLOR_ATTACHMENT0_OES = 0x8CE0
GL_FRAMEBUFFER_COMPLETE_OES = 0x8CD5
GL_RGBA8_OES = 0x8058
GL_RGB565_OES = 0x8D62

_GL_ERROR_NAMES = {
    GL_INVALID_ENUM: "GL_INVALID_ENUM",
    GL_INVALID_VALUE: "GL_INVALID_VALUE",
    GL_INVALID_OPERATION: "GL_INVALID_OPERATION",
    GL_STACK_OVERFLOW: "GL_STACK_OVERFLOW",
    GL_STACK_UNDERFLOW: "GL_STACK_UNDERFLOW",
    GL_OUT_OF_MEMORY: "GL_OUT_OF_MEMORY",
    GL_INVALID_FRAMEBUFFER_OPERATION_OES: "GL_INVALID_FRAMEBUFFER_OPERATION_OES",
}

_VERTEX_TYPE_SIZE = {GL_BYTE: 1, GL_SHORT: 2, GL_FIXED: 4, GL_FLOAT: 4}
_INDEX_DTYPE = {GL_UNSIGNED_BYTE: np.uint8, GL_UNSIGNED_SHORT: np.uint16,
                GL_UNSIGNED_INT: np.uint32}

# --------------------------------------------------------------------------
# EGL enums
# --------------------------------------------------------------------------
EGL_SUCCESS = 0x3000
EGL_NONE = 0x3038
EGL_ALPHA_SIZE = 0x3021
EGL_BLUE_SIZE = 0x3022
EGL_GREEN_SIZE = 0x3023
EGL_RED_SIZE = 0x3024
EGL_DEPTH_SIZE = 0x3025
EGL_STENCIL_SIZE = 0x3026
EGL_CONFIG_CAVEAT = 0x3027
EGL_SAMPLES = 0x3031
EGL_SAMPLE_BUFFERS = 0x3032
EGL_SURFACE_TYPE = 0x3033
EGL_RENDERABLE_TYPE = 0x3040
EGL_VENDOR = 0x3053
EGL_VERSION = 0x3054
EGL_EXTENSIONS = 0x3055
EGL_HEIGHT = 0x3056
EGL_WIDTH = 0x3057
EGL_CLIENT_APIS = 0x308D
EGL_CONTEXT_CLIENT_VERSION = 0x3098
EGL_OPENGL_ES_API = 0x30A0
EGL_PBUFFER_BIT = 0x0001
EGL_OPENGL_ES_BIT = 0x0001
EGL_PLATFORM_SURFACELESS_MESA = 0x31DD

_EGL_ERROR_NAMES = {
    0x3000: "EGL_SUCCESS", 0x3001: "EGL_NOT_INITIALIZED", 0x3002: "EGL_BAD_ACCESS",
    0x3003: "EGL_BAD_ALLOC", 0x3004: "EGL_BAD_ATTRIBUTE", 0x3005: "EGL_BAD_CONFIG",
    0x3006: "EGL_BAD_CONTEXT", 0x3007: "EGL_BAD_CURRENT_SURFACE",
    0x3008: "EGL_BAD_DISPLAY", 0x3009: "EGL_BAD_MATCH", 0x300A: "EGL_BAD_NATIVE_PIXMAP",
    0x300B: "EGL_BAD_NATIVE_WINDOW", 0x300C: "EGL_BAD_PARAMETER",
    0x300D: "EGL_BAD_SURFACE", 0x300E: "EGL_CONTEXT_LOST",
}

_INSTALL_HINT = "run scripts/install_oracle_deps.sh as root"


class OracleUnavailable(RuntimeError):
    """The GLES 1.1 oracle could not be brought up; ``reason`` says where."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class GLError(RuntimeError):
    """GL reported an error (glGetError) while the oracle ran a request."""

    def __init__(self, code: int, where: str):
        self.code = code
        self.name = _GL_ERROR_NAMES.get(code, hex(code))
        self.where = where
        super().__init__(f"{self.name} (0x{code:04X}) after {where}")


# --------------------------------------------------------------------------
# numpy helpers (float64, math orientation: v_out = M @ v_in)
# --------------------------------------------------------------------------
def _vec3(v: Any, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,):
        raise ValueError(f"{what} must have 3 components, got {v!r}")
    return a


def look_at(eye: Sequence[float], center: Sequence[float],
            up: Sequence[float]) -> np.ndarray:
    """The gluLookAt matrix (ES 1.1 has no GLU)."""
    e, c, u = _vec3(eye, "eye"), _vec3(center, "center"), _vec3(up, "up")
    f = c - e
    nf = np.linalg.norm(f)
    if nf == 0.0:
        raise ValueError("eye and center coincide")
    f = f / nf
    s = np.cross(f, u)
    ns = np.linalg.norm(s)
    if ns == 0.0:
        raise ValueError("up is parallel to the view direction")
    s = s / ns
    uu = np.cross(s, f)
    m = np.identity(4)
    m[0, :3] = s
    m[1, :3] = uu
    m[2, :3] = -f
    t = np.identity(4)
    t[:3, 3] = -e
    return m @ t


def frustum_matrix(left: float, right: float, bottom: float, top: float,
                   near: float, far: float) -> np.ndarray:
    """The glFrustum matrix."""
    if not (near > 0 and far > 0 and left != right and bottom != top and near != far):
        raise ValueError(f"bad frustum {(left, right, bottom, top, near, far)!r}")
    w, h, d = right - left, top - bottom, far - near
    return np.array([
        [2 * near / w, 0, (right + left) / w, 0],
        [0, 2 * near / h, (top + bottom) / h, 0],
        [0, 0, -(far + near) / d, -2 * far * near / d],
        [0, 0, -1, 0],
    ], dtype=np.float64)


def camera_frustum(camera: dict, width: int, height: int) -> tuple:
    """(l, r, b, t, n, f) that ``coverage`` passes to glFrustumf."""
    if "frustum" in camera:
        if "fovy" in camera:
            raise ValueError("camera has both fovy and frustum")
        fr = tuple(float(x) for x in camera["frustum"])
        if len(fr) != 6:
            raise ValueError("frustum must be (l, r, b, t, n, f)")
        for key, idx in (("near", 4), ("far", 5)):
            if key in camera and float(camera[key]) != fr[idx]:
                raise ValueError(f"camera {key} disagrees with frustum")
        return fr
    if "fovy" not in camera:
        raise ValueError("camera needs fovy (with near, far) or frustum")
    try:
        n, f = float(camera["near"]), float(camera["far"])
    except KeyError as exc:
        raise ValueError(f"camera with fovy needs {exc.args[0]}") from None
    aspect = float(camera.get("aspect", width / height))
    top = n * math.tan(math.radians(float(camera["fovy"])) / 2.0)
    right = top * aspect
    return (-right, right, -top, top, n, f)


def camera_projection(camera: dict, width: int, height: int) -> np.ndarray:
    """Frustum @ look-at: the GL_PROJECTION matrix ``coverage`` sets up."""
    return frustum_matrix(*camera_frustum(camera, width, height)) @ look_at(
        camera["eye"], camera["center"], camera["up"])


def pack_matrix(m: Any) -> list:
    """Math-orientation 4x4 -> 16 floats in GL's column-major order."""
    a = np.asarray(m, dtype=np.float64)
    if a.shape != (4, 4):
        raise ValueError(f"expected a 4x4 matrix, got shape {a.shape}")
    return [float(x) for x in a.T.reshape(16)]


def _m16(values: Any, what: str):
    a = np.asarray(values, dtype=np.float32)
    if a.ndim != 1 or a.shape[0] != 16:
        raise ValueError(
            f"{what} takes 16 numbers in GL column-major order (got shape "
            f"{a.shape}); use pack_matrix(M) for a math-orientation 4x4")
    return (ctypes.c_float * 16)(*a.tolist())


# --------------------------------------------------------------------------
# EGL / GLES loading (ctypes)
# --------------------------------------------------------------------------
_c_void_p = ctypes.c_void_p
_c_int = ctypes.c_int32
_c_uint = ctypes.c_uint32
_c_float = ctypes.c_float
_P_int = ctypes.POINTER(_c_int)
_P_float = ctypes.POINTER(_c_float)

_EGL_PROTOS = {
    "eglGetError": (_c_int, []),
    "eglGetProcAddress": (_c_void_p, [ctypes.c_char_p]),
    "eglGetDisplay": (_c_void_p, [_c_void_p]),
    "eglInitialize": (_c_uint, [_c_void_p, _P_int, _P_int]),
    "eglQueryString": (ctypes.c_char_p, [_c_void_p, _c_int]),
    "eglBindAPI": (_c_uint, [_c_uint]),
    "eglChooseConfig": (_c_uint, [_c_void_p, _P_int, ctypes.POINTER(_c_void_p),
                                  _c_int, _P_int]),
    "eglGetConfigAttrib": (_c_uint, [_c_void_p, _c_void_p, _c_int, _P_int]),
    "eglCreatePbufferSurface": (_c_void_p, [_c_void_p, _c_void_p, _P_int]),
    "eglCreateContext": (_c_void_p, [_c_void_p, _c_void_p, _c_void_p, _P_int]),
    "eglMakeCurrent": (_c_uint, [_c_void_p, _c_void_p, _c_void_p, _c_void_p]),
    "eglDestroySurface": (_c_uint, [_c_void_p, _c_void_p]),
    "eglDestroyContext": (_c_uint, [_c_void_p, _c_void_p]),
}

_F = _c_float
_GL_PROTOS = {
    "glGetError": (_c_uint, []),
    "glGetString": (ctypes.c_char_p, [_c_uint]),
    "glGetFloatv": (None, [_c_uint, _P_float]),
    "glGetIntegerv": (None, [_c_uint, _P_int]),
    "glMatrixMode": (None, [_c_uint]),
    "glLoadIdentity": (None, []),
    "glPushMatrix": (None, []),
    "glPopMatrix": (None, []),
    "glTranslatef": (None, [_F, _F, _F]),
    "glRotatef": (None, [_F, _F, _F, _F]),
    "glScalef": (None, [_F, _F, _F]),
    "glLoadMatrixf": (None, [_P_float]),
    "glMultMatrixf": (None, [_P_float]),
    "glFrustumf": (None, [_F, _F, _F, _F, _F, _F]),
    "glViewport": (None, [_c_int, _c_int, _c_int, _c_int]),
    "glClearColor": (None, [_F, _F, _F, _F]),
    "glClear": (None, [_c_uint]),
    "glEnable": (None, [_c_uint]),
    "glDisable": (None, [_c_uint]),
    "glEnableClientState": (None, [_c_uint]),
    "glDisableClientState": (None, [_c_uint]),
    "glColor4f": (None, [_F, _F, _F, _F]),
    "glVertexPointer": (None, [_c_int, _c_uint, _c_int, _c_void_p]),
    "glDrawArrays": (None, [_c_uint, _c_int, _c_int]),
    "glDrawElements": (None, [_c_uint, _c_int, _c_uint, _c_void_p]),
    "glPixelStorei": (None, [_c_uint, _c_int]),
    "glReadPixels": (None, [_c_int, _c_int, _c_int, _c_int, _c_uint, _c_uint,
                            _c_void_p]),
    "glFinish": (None, []),
}
# OES_framebuffer_object entry points, fetched with eglGetProcAddress.
_FBO_PROTOS = {
    "glGenFramebuffersOES": (None, [_c_int, ctypes.POINTER(_c_uint)]),
    "glBindFramebufferOES": (None, [_c_uint, _c_uint]),
    "glGenRenderbuffersOES": (None, [_c_int, ctypes.POINTER(_c_uint)]),
    "glBindRenderbufferOES": (None, [_c_uint, _c_uint]),
    "glRenderbufferStorageOES": (None, [_c_uint, _c_uint, _c_int, _c_int]),
    "glFramebufferRenderbufferOES": (None, [_c_uint, _c_uint, _c_uint, _c_uint]),
    "glCheckFramebufferStatusOES": (_c_uint, [_c_uint]),
    "glDeleteFramebuffersOES": (None, [_c_int, ctypes.POINTER(_c_uint)]),
    "glDeleteRenderbuffersOES": (None, [_c_int, ctypes.POINTER(_c_uint)]),
}


class _Lib:
    """Named ctypes functions with explicit prototypes."""

    def __init__(self, name: str, protos: dict, dll=None, getproc=None):
        self.name = name
        for fname, (restype, argtypes) in protos.items():
            if dll is not None:
                try:
                    fn = getattr(dll, fname)
                except AttributeError:
                    raise OracleUnavailable(
                        f"{name} does not export {fname}") from None
                fn.restype, fn.argtypes = restype, argtypes
            else:
                addr = getproc(fname.encode())
                if not addr:
                    raise OracleUnavailable(
                        f"eglGetProcAddress({fname}) returned NULL")
                fn = ctypes.CFUNCTYPE(restype, *argtypes)(addr)
            setattr(self, fname, fn)


def _egl_err(egl) -> str:
    code = egl.eglGetError()
    return f"{_EGL_ERROR_NAMES.get(code, hex(code))} (0x{code:04X})"


def _load(soname: str, package: str):
    try:
        return ctypes.CDLL(soname)
    except OSError as exc:
        raise OracleUnavailable(
            f"cannot load {soname} (Debian package {package}): {exc}; "
            f"{_INSTALL_HINT}") from None


class _Display:
    """The process-wide initialised EGL display (never terminated:
    eglTerminate would kill the contexts of every other oracle)."""

    def __init__(self):
        self.egl = _Lib("libEGL.so.1", _EGL_PROTOS, _load("libEGL.so.1", "libegl1"))
        egl = self.egl
        client_ext = (egl.eglQueryString(None, EGL_EXTENSIONS) or b"").decode()
        self.client_extensions = client_ext.split()
        dpy = None
        if "EGL_MESA_platform_surfaceless" in self.client_extensions:
            # EGL 1.5 core eglGetPlatformDisplay if the loader exports it,
            # else the EXT one; both take NULL attribs here.
            addr = egl.eglGetProcAddress(b"eglGetPlatformDisplay") or \
                egl.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
            if addr:
                get = ctypes.CFUNCTYPE(_c_void_p, _c_uint, _c_void_p, _c_void_p)(addr)
                dpy = get(EGL_PLATFORM_SURFACELESS_MESA, None, None)
                self.how = "eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA)"
        if not dpy:
            # Old Mesa: EGL_PLATFORM=surfaceless (set at import) picks it.
            dpy = egl.eglGetDisplay(None)
            self.how = f"eglGetDisplay(EGL_DEFAULT_DISPLAY), EGL_PLATFORM={os.environ.get('EGL_PLATFORM')}"
        if not dpy:
            raise OracleUnavailable(
                f"no EGL display via {self.how}: {_egl_err(egl)}; client "
                f"extensions: {client_ext or '(none)'}; is libegl-mesa0 "
                f"installed? {_INSTALL_HINT}")
        major, minor = _c_int(), _c_int()
        if not egl.eglInitialize(dpy, ctypes.byref(major), ctypes.byref(minor)):
            raise OracleUnavailable(
                f"eglInitialize failed on {self.how}: {_egl_err(egl)}; is "
                f"libegl-mesa0 / libgl1-mesa-dri installed? {_INSTALL_HINT}")
        self.dpy = dpy
        self.version = (major.value, minor.value)
        def q(e):
            return (egl.eglQueryString(dpy, e) or b"").decode()
        self.vendor = q(EGL_VENDOR)
        self.client_apis = q(EGL_CLIENT_APIS)
        self.extensions = q(EGL_EXTENSIONS).split()
        if "OpenGL_ES" not in self.client_apis.split():
            raise OracleUnavailable(
                f"EGL display ({self.vendor} {self.version}) offers no "
                f"OpenGL ES (EGL_CLIENT_APIS={self.client_apis!r})")
        self.gles = None  # loaded on first make-current

    def gles1(self):
        if self.gles is None:
            self.gles = _Lib("libGLESv1_CM.so.1", _GL_PROTOS,
                             _load("libGLESv1_CM.so.1", "libgles1"))
        return self.gles


_display_lock = threading.Lock()
_display: _Display | None = None
_display_failure: str | None = None


def _get_display() -> _Display:
    global _display, _display_failure
    with _display_lock:
        if _display is None:
            if _display_failure is not None:
                raise OracleUnavailable(_display_failure)
            try:
                _display = _Display()
            except OracleUnavailable as exc:
                _display_failure = exc.reason
                raise
        return _display


def _attribs(*pairs: int):
    vals = list(pairs) + [EGL_NONE]
    return (_c_int * len(vals))(*vals)


# --------------------------------------------------------------------------
# The oracle
# --------------------------------------------------------------------------
class Gles1Oracle:
    """A headless OpenGL ES 1.1 context on Mesa's software rasteriser.

    ``target``: "pbuffer", "fbo" (surfaceless context + OES_framebuffer_object
    renderbuffer), or "auto" (pbuffer, else fbo).
    """

    def __init__(self, width: int, height: int, target: str = "auto"):
        if int(width) <= 0 or int(height) <= 0:
            raise ValueError(f"bad size {width}x{height}")
        if target not in ("auto", "pbuffer", "fbo"):
            raise ValueError(f"target must be auto, pbuffer or fbo, not {target!r}")
        self.width, self.height = int(width), int(height)
        self._ctx = self._surf = None
        self._fbo = self._rb = 0
        self._closed = False
        d = self._d = _get_display()
        egl = d.egl
        if not egl.eglBindAPI(EGL_OPENGL_ES_API):
            raise OracleUnavailable(f"eglBindAPI(EGL_OPENGL_ES_API) failed: {_egl_err(egl)}")
        try:
            if target in ("auto", "pbuffer"):
                try:
                    self._open_pbuffer()
                except OracleUnavailable:
                    if target == "pbuffer":
                        raise
                    self._teardown()
                    self._open_fbo()
            else:
                self._open_fbo()
            self._check_context()
        except BaseException:
            self._teardown()
            raise

    # -- bring-up ---------------------------------------------------------
    def _choose_config(self, surface_bit: int):
        egl, dpy = self._d.egl, self._d.dpy
        attrs = _attribs(EGL_RENDERABLE_TYPE, EGL_OPENGL_ES_BIT,
                         EGL_SURFACE_TYPE, surface_bit,
                         EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                         EGL_ALPHA_SIZE, 8)
        cap = 256
        configs = (_c_void_p * cap)()
        n = _c_int()
        if not egl.eglChooseConfig(dpy, attrs, configs, cap, ctypes.byref(n)):
            raise OracleUnavailable(f"eglChooseConfig failed: {_egl_err(egl)}")

        def attr(cfg, a):
            v = _c_int()
            egl.eglGetConfigAttrib(dpy, cfg, a, ctypes.byref(v))
            return v.value

        # Exactly RGBA8888, single-sampled: the readback is then exact.
        for i in range(n.value):
            cfg = configs[i]
            if ([attr(cfg, a) for a in (EGL_RED_SIZE, EGL_GREEN_SIZE,
                                        EGL_BLUE_SIZE, EGL_ALPHA_SIZE)]
                    == [8, 8, 8, 8] and attr(cfg, EGL_SAMPLES) == 0):
                return cfg
        kind = "pbuffer" if surface_bit else "surfaceless"
        raise OracleUnavailable(
            f"no single-sampled RGBA8888 OpenGL ES 1 EGL config for {kind} "
            f"({n.value} ES configs matched the minimum) on {self._d.vendor}")

    def _create_context(self, cfg):
        egl = self._d.egl
        ctx = egl.eglCreateContext(self._d.dpy, cfg, None,
                                   _attribs(EGL_CONTEXT_CLIENT_VERSION, 1))
        if not ctx:
            raise OracleUnavailable(
                f"eglCreateContext(EGL_CONTEXT_CLIENT_VERSION=1) failed: {_egl_err(egl)}")
        self._ctx = ctx

    def _open_pbuffer(self):
        egl = self._d.egl
        cfg = self._choose_config(EGL_PBUFFER_BIT)
        surf = egl.eglCreatePbufferSurface(
            self._d.dpy, cfg, _attribs(EGL_WIDTH, self.width, EGL_HEIGHT, self.height))
        if not surf:
            raise OracleUnavailable(
                f"eglCreatePbufferSurface({self.width}x{self.height}) failed: {_egl_err(egl)}")
        self._surf = surf
        self._create_context(cfg)
        self._make_current()
        self.target = "pbuffer"

    def _open_fbo(self):
        if "EGL_KHR_surfaceless_context" not in self._d.extensions:
            raise OracleUnavailable(
                "no pbuffer config and no EGL_KHR_surfaceless_context: nowhere to render")
        cfg = self._choose_config(0)
        self._create_context(cfg)
        self._make_current()
        gl = self._d.gles1()
        ext = (gl.glGetString(GL_EXTENSIONS) or b"").decode().split()
        if "GL_OES_framebuffer_object" not in ext:
            raise OracleUnavailable(
                "surfaceless context without GL_OES_framebuffer_object: nowhere to render")
        fbo = _FboFuncs(self._d)
        fmt = GL_RGBA8_OES if "GL_OES_rgb8_rgba8" in ext else None
        if fmt is None:
            raise OracleUnavailable("GL_OES_rgb8_rgba8 missing: no RGBA8 renderbuffer")
        name = _c_uint()
        fbo.glGenRenderbuffersOES(1, ctypes.byref(name))
        self._rb = name.value
        fbo.glBindRenderbufferOES(GL_RENDERBUFFER_OES, self._rb)
        fbo.glRenderbufferStorageOES(GL_RENDERBUFFER_OES, fmt, self.width, self.height)
        fbo.glGenFramebuffersOES(1, ctypes.byref(name))
        self._fbo = name.value
        fbo.glBindFramebufferOES(GL_FRAMEBUFFER_OES, self._fbo)
        fbo.glFramebufferRenderbufferOES(GL_FRAMEBUFFER_OES, GL_COLOR_ATTACHMENT0_OES,
                                         GL_RENDERBUFFER_OES, self._rb)
        status = fbo.glCheckFramebufferStatusOES(GL_FRAMEBUFFER_OES)
        if status != GL_FRAMEBUFFER_COMPLETE_OES:
            raise OracleUnavailable(f"OES framebuffer incomplete: status 0x{status:04X}")
        self._fbo_funcs = fbo
        self.target = "fbo"

    def _check_context(self):
        gl = self._d.gles1()
        def s(e):
            return (gl.glGetString(e) or b"").decode()
        self.gl_version, self.gl_renderer, self.gl_vendor = (
            s(GL_VERSION), s(GL_RENDERER), s(GL_VENDOR))
        self.gl_extensions = s(GL_EXTENSIONS).split()
        if not self.gl_version.startswith("OpenGL ES-CM 1."):
            raise OracleUnavailable(
                f"context is not OpenGL ES 1.x common profile: GL_VERSION="
                f"{self.gl_version!r}, GL_RENDERER={self.gl_renderer!r}")
        if not any(k in self.gl_renderer.lower() for k in ("llvmpipe", "softpipe", "swrast")):
            raise OracleUnavailable(
                f"renderer {self.gl_renderer!r} is not Mesa's software rasteriser "
                f"(llvmpipe/softpipe); is LIBGL_ALWAYS_SOFTWARE overridden?")
        self._drain_errors()

    @property
    def info(self) -> dict:
        d = self._d
        return dict(egl_display=d.how, egl_vendor=d.vendor, egl_version=d.version,
                    target=self.target, gl_version=self.gl_version,
                    gl_renderer=self.gl_renderer, gl_vendor=self.gl_vendor)

    # -- lifetime -----------------------------------------------------------
    def _make_current(self):
        if self._closed:
            raise RuntimeError("Gles1Oracle is closed")
        egl = self._d.egl
        if not egl.eglBindAPI(EGL_OPENGL_ES_API):
            raise OracleUnavailable(f"eglBindAPI failed: {_egl_err(egl)}")
        if not egl.eglMakeCurrent(self._d.dpy, self._surf, self._surf, self._ctx):
            raise OracleUnavailable(f"eglMakeCurrent failed: {_egl_err(egl)}")

    def _teardown(self):
        d = self._d
        egl = d.egl
        if self._ctx and (self._fbo or self._rb):
            try:
                if egl.eglMakeCurrent(d.dpy, self._surf, self._surf, self._ctx):
                    f = self._fbo_funcs if hasattr(self, "_fbo_funcs") else _FboFuncs(d)
                    if self._fbo:
                        f.glDeleteFramebuffersOES(1, ctypes.byref(_c_uint(self._fbo)))
                    if self._rb:
                        f.glDeleteRenderbuffersOES(1, ctypes.byref(_c_uint(self._rb)))
            except OracleUnavailable:
                pass
        self._fbo = self._rb = 0
        egl.eglMakeCurrent(d.dpy, None, None, None)
        if self._ctx:
            egl.eglDestroyContext(d.dpy, self._ctx)
            self._ctx = None
        if self._surf:
            egl.eglDestroySurface(d.dpy, self._surf)
            self._surf = None

    def close(self):
        if not self._closed:
            self._teardown()
            self._closed = True

    def __enter__(self) -> "Gles1Oracle":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- GL helpers -----------------------------------------------------------
    def _drain_errors(self):
        gl = self._d.gles1()
        for _ in range(16):
            if gl.glGetError() == GL_NO_ERROR:
                return

    def _check(self, where: str):
        code = self._d.gles1().glGetError()
        if code != GL_NO_ERROR:
            self._drain_errors()
            raise GLError(code, where)

    def _get_matrix(self, pname: int) -> np.ndarray:
        buf = (_c_float * 16)()
        self._d.gles1().glGetFloatv(pname, buf)
        self._check(f"glGetFloatv(0x{pname:04X})")
        # GL hands out column-major; transposing gives v_out = M @ v_in.
        return np.array(buf[:], dtype=np.float64).reshape(4, 4).T

    def _reset_matrix_stack(self, mode: int, depth_pname: int):
        gl = self._d.gles1()
        gl.glMatrixMode(mode)
        depth = _c_int()
        gl.glGetIntegerv(depth_pname, ctypes.byref(depth))
        for _ in range(max(0, depth.value - 1)):
            gl.glPopMatrix()
        gl.glLoadIdentity()
        self._check("resetting the matrix stack")

    def _apply_ops(self, ops: Iterable[Sequence]):
        gl = self._d.gles1()
        for i, op in enumerate(ops):
            if not isinstance(op, (tuple, list)) or not op:
                raise ValueError(f"op #{i} must be a non-empty tuple, got {op!r}")
            name, args = op[0], tuple(op[1:])
            arity = {"load_identity": 0, "translate": 3, "rotate": 4, "scale": 3,
                     "load": 1, "mult": 1, "push": 0, "pop": 0}.get(name)
            if arity is None:
                raise ValueError(f"op #{i}: unknown op {name!r}")
            if len(args) != arity:
                raise ValueError(f"op #{i}: {name} takes {arity} arguments, got {op!r}")
            if name == "load_identity":
                gl.glLoadIdentity()
            elif name == "translate":
                gl.glTranslatef(*map(float, args))
            elif name == "rotate":
                gl.glRotatef(*map(float, args))
            elif name == "scale":
                gl.glScalef(*map(float, args))
            elif name == "load":
                gl.glLoadMatrixf(_m16(args[0], "load"))
            elif name == "mult":
                gl.glMultMatrixf(_m16(args[0], "mult"))
            elif name == "push":
                gl.glPushMatrix()
            else:
                gl.glPopMatrix()
            self._check(f"op #{i} {op!r}")

    # -- public API -------------------------------------------------------------
    def modelview_after(self, ops: Iterable[Sequence]) -> np.ndarray:
        """GL_MODELVIEW_MATRIX after ``ops`` from identity (see module doc)."""
        self._make_current()
        self._reset_matrix_stack(GL_MODELVIEW, GL_MODELVIEW_STACK_DEPTH)
        self._apply_ops(ops)
        return self._get_matrix(GL_MODELVIEW_MATRIX)

    def _setup_camera(self, camera: dict):
        gl = self._d.gles1()
        frustum = camera_frustum(camera, self.width, self.height)
        la = look_at(camera["eye"], camera["center"], camera["up"])
        self._reset_matrix_stack(GL_PROJECTION, GL_PROJECTION_STACK_DEPTH)
        gl.glFrustumf(*frustum)
        self._check(f"glFrustumf{tuple(frustum)}")
        gl.glMultMatrixf(_m16(pack_matrix(la), "look_at"))
        self._check("glMultMatrixf(look_at)")

    def projection_after(self, camera: dict) -> np.ndarray:
        """GL_PROJECTION_MATRIX after the camera set-up of ``coverage``."""
        self._make_current()
        self._setup_camera(camera)
        return self._get_matrix(GL_PROJECTION_MATRIX)

    def render(self, draws: Iterable[dict], camera: dict) -> np.ndarray:
        """(H, W, 4) uint8 RGBA, row 0 = top; white draws on black."""
        self._make_current()
        gl = self._d.gles1()
        gl.glViewport(0, 0, self.width, self.height)
        for cap in (GL_LIGHTING, GL_DEPTH_TEST, GL_CULL_FACE, GL_BLEND, GL_ALPHA_TEST,
                    GL_FOG, GL_TEXTURE_2D, GL_DITHER, GL_MULTISAMPLE, GL_SCISSOR_TEST,
                    GL_STENCIL_TEST, GL_COLOR_LOGIC_OP):
            gl.glDisable(cap)
        for arr in (GL_NORMAL_ARRAY, GL_COLOR_ARRAY, GL_TEXTURE_COORD_ARRAY):
            gl.glDisableClientState(arr)
        gl.glClearColor(0.0, 0.0, 0.0, 1.0)
        gl.glClear(GL_COLOR_BUFFER_BIT)
        self._check("render state set-up")
        self._setup_camera(camera)
        keep = []  # client arrays must outlive the draw calls
        for i, draw in enumerate(draws):
            keep.append(self._draw(i, draw))
        gl.glFinish()
        out = np.empty((self.height, self.width, 4), dtype=np.uint8)
        gl.glPixelStorei(GL_PACK_ALIGNMENT, 1)
        gl.glReadPixels(0, 0, self.width, self.height, GL_RGBA, GL_UNSIGNED_BYTE,
                        out.ctypes.data_as(_c_void_p))
        self._check("glReadPixels")
        del keep
        return np.ascontiguousarray(out[::-1])  # GL rows are bottom-up

    def coverage(self, draws: Iterable[dict], camera: dict) -> np.ndarray:
        """(H, W) bool, row 0 = top: which pixels the draws cover."""
        return self.render(draws, camera)[..., 0] > 127

    def _draw(self, i: int, draw: dict):
        gl = self._d.gles1()
        known = {"mode", "vertices", "size", "type", "stride", "count", "first",
                 "indices", "index_type", "modelview"}
        unknown = set(draw) - known
        if unknown:
            raise ValueError(f"draw #{i}: unknown keys {sorted(unknown)}")
        try:
            mode, count = int(draw["mode"]), int(draw["count"])
            vdata = _as_bytes(draw["vertices"])
        except KeyError as exc:
            raise ValueError(f"draw #{i} needs {exc.args[0]!r}") from None
        size = int(draw.get("size", 3))
        vtype = int(draw.get("type", GL_FLOAT))
        stride = int(draw.get("stride", 0))
        first = int(draw.get("first", 0))
        if vtype not in _VERTEX_TYPE_SIZE:
            raise ValueError(f"draw #{i}: vertex type 0x{vtype:04X} is not "
                             "GL_BYTE/GL_SHORT/GL_FIXED/GL_FLOAT")
        if count < 0 or first < 0 or stride < 0:
            raise ValueError(f"draw #{i}: negative count/first/stride")
        step = stride or size * _VERTEX_TYPE_SIZE[vtype]
        vlen = size * _VERTEX_TYPE_SIZE[vtype]

        idata = None
        if draw.get("indices") is not None:
            itype = int(draw.get("index_type", GL_UNSIGNED_SHORT))
            if itype not in _INDEX_DTYPE:
                raise ValueError(f"draw #{i}: index type 0x{itype:04X} unsupported")
            idata = _as_bytes(draw["indices"])
            isz = np.dtype(_INDEX_DTYPE[itype]).itemsize
            if (first + count) * isz > len(idata):
                raise ValueError(f"draw #{i}: {first}+{count} indices need "
                                 f"{(first + count) * isz} bytes, got {len(idata)}")
            used = np.frombuffer(bytes(idata), dtype=_INDEX_DTYPE[itype],
                                 count=count, offset=first * isz)
            top = int(used.max()) if count else -1
        else:
            top = first + count - 1
        if top >= 0 and top * step + vlen > len(vdata):
            raise ValueError(f"draw #{i}: vertex {top} needs {top * step + vlen} "
                             f"bytes of vertices, got {len(vdata)}")

        self._reset_matrix_stack(GL_MODELVIEW, GL_MODELVIEW_STACK_DEPTH)
        self._apply_ops(draw.get("modelview") or ())
        gl.glColor4f(1.0, 1.0, 1.0, 1.0)
        gl.glEnableClientState(GL_VERTEX_ARRAY)
        gl.glVertexPointer(size, vtype, stride, ctypes.addressof(vdata))
        self._check(f"draw #{i} glVertexPointer({size}, 0x{vtype:04X}, {stride})")
        if idata is None:
            gl.glDrawArrays(mode, first, count)
            self._check(f"draw #{i} glDrawArrays(0x{mode:X}, {first}, {count})")
        else:
            gl.glDrawElements(mode, count, itype, ctypes.addressof(idata) + first * isz)
            self._check(f"draw #{i} glDrawElements(0x{mode:X}, {count}, 0x{itype:04X})")
        gl.glDisableClientState(GL_VERTEX_ARRAY)
        return vdata, idata


class _FboFuncs(_Lib):
    def __init__(self, d: _Display):
        super().__init__("OES_framebuffer_object", _FBO_PROTOS,
                         getproc=d.egl.eglGetProcAddress)


def _as_bytes(data: Any):
    """Copy any bytes-like object into a ctypes char array GL can read."""
    if isinstance(data, np.ndarray):
        data = np.ascontiguousarray(data).tobytes()
    mv = memoryview(data).cast("B")
    return (ctypes.c_char * max(1, mv.nbytes)).from_buffer_copy(
        mv.tobytes() if mv.nbytes else b"\0")
