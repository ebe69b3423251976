"""RC_RENDERING_HINT through the whole stack: the OPTION bits of API.md (DONT_CARE 0/0/0,
FASTEST adaptive 1 size 16, NICEST super sampling, FASTEST_AND_NICEST both), read back from
the device's registers, and what the image shows: super sampling blends the edges of a
triangle (colours between the triangle's and the background's), adaptive rendering is not
modelled, so FASTEST renders the DONT_CARE image."""
import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import Context
from rchal.spec.registers import OPTION

W, H = 64, 48


def frame(mode):
    rcHint(RC_RENDERING_HINT, mode)
    rcClearColor(0.0, 0.0, 0.5, 1.0)
    rcViewport(0, 0, W, H)
    rcMatrixMode(RC_PROJECTION)
    rcLoadIdentity()
    rcuPerspective(60.0, W / H, 0.1, 100.0)
    rcMatrixMode(RC_MODELVIEW)
    rcLoadIdentity()
    rcuLookAt(0, 0, 3, 0, 0, 0, 0, 1, 0)
    rcStaticSceneBegin()
    rcBindMaterial(1)
    rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [1, 1, 0, 0])
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, np.array([[0, 1, 0], [-1.1, -0.8, 0], [1, -1, 0]], np.float32))
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    rcStaticSceneEnd()
    rcFinish()
    assert rcGetError() == RC_NO_ERROR
    return rcReadPixels(0, 0, W, H, RC_RGB, RC_UNSIGNED_BYTE).astype(int)


def test_the_rendering_hint_programs_the_option_bits_and_nicest_blends_the_edges():
    images, bits = {}, {}
    for mode in (RC_DONT_CARE, RC_FASTEST, RC_NICEST, RC_FASTEST_AND_NICEST):
        with Context(W, H) as ctx:
            images[mode] = frame(mode)
            hal = ctx.driver.hal
            bits[mode] = tuple(int(hal.read_field(OPTION, f))
                               for f in ("super_sampling", "adaptive_render", "adaptive_size"))
    assert bits == {RC_DONT_CARE: (0, 0, 0), RC_FASTEST: (0, 1, 16), RC_NICEST: (1, 0, 0),
                    RC_FASTEST_AND_NICEST: (1, 1, 16)}
    plain, nicest = images[RC_DONT_CARE], images[RC_NICEST]
    np.testing.assert_array_equal(images[RC_FASTEST], plain)
    np.testing.assert_array_equal(images[RC_FASTEST_AND_NICEST], nicest)

    def colours(img):
        return {tuple(c) for c in img.reshape(-1, 3)}

    assert len(colours(plain)) <= 3                     # triangle, background (and the edge's own)
    assert len(colours(nicest)) >= len(colours(plain)) + 2
    # the blended pixels lie on the triangle's outline: where the plain image changes colour
    blended = ~np.isin(nicest.reshape(-1, 3).view([("", int)] * 3), plain.reshape(-1, 3).view([("", int)] * 3))
    change = np.zeros((H, W), bool)
    change[:, 1:] |= (plain[:, 1:] != plain[:, :-1]).any(-1)
    change[:, :-1] |= (plain[:, 1:] != plain[:, :-1]).any(-1)
    change[1:] |= (plain[1:] != plain[:-1]).any(-1)
    change[:-1] |= (plain[1:] != plain[:-1]).any(-1)
    assert blended.reshape(H, W)[~change].sum() == 0
