"""The driver-level example of docs/ddk.md renders what its scene says."""

from examples.ddk_by_hand import render


def test_ddk_example():
    img = render(160, 120).astype(int)
    top = img[2, 80]
    floor = img[115, 80]
    tri = img[60, 80]                  # the triangle's interior seen from (0, 1, 4)
    assert tuple(top) == (25, 25, 76)  # background (0.1, 0.1, 0.3): floor(c * 256)
    assert floor[0] > 150 and floor[1] < 60 and floor[2] < 60
    assert tri[0] > 150 and tri[1] > 150 and tri[2] < 60
