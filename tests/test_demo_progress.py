"""The demo's progress: the compile line takes the tqdm bar's place while kernels compile,
then stays above the bar as a log line, and the bar names the example again."""
import io

from tqdm import tqdm

from examples.demo import compile_line, table
from rcapi.framework import FrameLog, RunLog


def test_compile_line_on_the_bar():
    out = io.StringIO()
    with tqdm(total=6, file=out, disable=False, ncols=200) as bar:
        show, example = compile_line(bar)
        example("guide_c_earth")
        show("compiling the device kernels for f24 and f32 (first run only, cached in /c) 3 s", False)
        assert bar.desc.startswith("compiling the device kernels for f24 and f32")
        show("compiling the device kernels for f24 and f32 (first run only, cached in /c) 9 s", True)
        assert bar.desc == "guide_c_earth"
        bar.update()
    text = out.getvalue()
    assert "compiling the device kernels for f24 and f32 (first run only, cached in /c) 9 s\n" in text


def test_compile_line_without_a_terminal(capsys):
    with tqdm(total=6, file=io.StringIO(), disable=True) as bar:
        show, example = compile_line(bar)
        example("guide_c_earth")
        show("compiling x 1 s", False)
        show("compiling x 2 s", False)
        show("compiling x 3 s", True)
    assert capsys.readouterr().err == "compiling x 1 s\ncompiling x 3 s\n"


def test_the_table_marks_the_examples_rendered_beside_a_warmup():
    """Rows of the examples rendered while the background warmup compiled carry ``*``; the
    others and every figure are as without the mark."""
    def run(name, total):
        r = RunLog(name=name, title=name, width=8, height=8, device=None, init=0.5)
        r.frames = [FrameLog(index=i, triangles=3, static_triangles=3, dynamic_triangles=0,
                             total=total) for i in range(3)]
        return r

    runs = [run("guide_a", 0.010), run("guide_b", 0.020)]
    plain, marked = table(runs).splitlines(), table(runs, frozenset({"guide_a"})).splitlines()
    assert "| guide_a *" in marked[2] and "*" not in marked[3] and "*" not in "".join(plain)
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in (plain[2], marked[2])]
    assert cells[0][1:] == cells[1][1:] and cells[1][0] == "guide_a *"
    assert cells[0][3] == "10.0"                          # frame 0 of guide_a, in ms
