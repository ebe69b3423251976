"""Entry points the RayCore context does not implement (API.md 0.1): each records
RC_INVALID_OPERATION and does nothing, whatever its arguments.

rcClear (a no-op) is in ``options``; rcTexSubImage2D (INVALID_OPERATION) in ``textures``;
rcReadPixels, which the vendor leaves unimplemented, is our readback extension (``frame``).
"""
from __future__ import annotations

from .entry import api
from .errors import invalid_operation

IN_HEADER = """rcAlphaFunc rcBlendFunc rcClipPlanef rcColorMask rcCullFace rcDepthRangef rcDepthMask
rcDepthFunc rcClearDepthf rcFrontFace rcScissor rcPixelStorei rcLineWidth rcLogicOp rcPointSize
rcTexEnvi rcTexEnviv rcTexEnvf rcTexEnvfv rcPolygonOffset rcStencilMask rcStencilOp rcStencilFunc
rcCopyTexImage2D rcCopyTexSubImage2D rcClearStencil rcOrthof""".split()
EXPORTED = """rcAlphaFuncx rcClipPlanex rcDepthRangex rcClearDepthx rcLineWidthx rcPointSizex
rcPolygonOffsetx rcTexEnvx rcTexEnvxv rcOrthox rcFogf rcFogfv rcFogx rcFogxv rcLightModelf
rcLightModelfv rcLightModelx rcLightModelxv rcNormal3f rcNormal3x rcMultiTexCoord4f
rcMultiTexCoord4x rcPointParameterf rcPointParameterfv rcPointParameterx rcPointParameterxv
rcSampleCoverage rcSampleCoveragex rcActiveTexture rcClientActiveTexture rcCompressedTexImage2D
rcCompressedTexSubImage2D rcGetClipPlanef rcGetClipPlanex rcGetTexEnvfv rcGetTexEnviv
rcGetTexEnvxv rcShadeModel""".split()
UNIMPLEMENTED = tuple(IN_HEADER + EXPORTED)


def _stub(name: str):
    def stub(ctx, *args, **kwargs):
        raise invalid_operation(f"{name} is not implemented by the RayCore API")
    stub.__name__ = stub.__qualname__ = name
    stub.__doc__ = "Not implemented by the RayCore API: records RC_INVALID_OPERATION (API.md 0.1)."
    return api(stub)


for _name in UNIMPLEMENTED:
    globals()[_name] = _stub(_name)
