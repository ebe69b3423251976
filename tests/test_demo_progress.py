"""The demo's progress: the compile line takes the tqdm bar's place while kernels compile,
then stays above the bar as a log line, and the bar names the example again."""
import io

from tqdm import tqdm

from examples.demo import compile_line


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
