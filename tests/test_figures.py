"""Figure export: every figure is written, twice gives the same bytes, the style holds."""

import pytest

from usvlos.paper import figures


def test_export_twice_gives_identical_bytes_and_strips_metadata(tmp_path):
    files_a = figures.export_all(tmp_path / "a", ["turning_circle", "vector_field_offset"])
    files_b = figures.export_all(tmp_path / "b", ["turning_circle", "vector_field_offset"])
    assert len(files_a) == 4
    for fa, fb in zip(files_a, files_b):
        assert open(fa, "rb").read() == open(fb, "rb").read()
    pdf = open(files_a[0], "rb").read()
    assert b"CreationDate" not in pdf and b"Matplotlib" not in pdf
    png = open(files_a[1], "rb").read()
    assert b"Software" not in png and png[:8] == b"\x89PNG\r\n\x1a\n"


def test_pdf_uses_truetype_fonts_and_png_is_300_dpi(tmp_path):
    from PIL import Image
    pdf, png = figures.export_all(tmp_path, ["vector_field_offset"])
    assert b"/FontFile2" in open(pdf, "rb").read()         # TrueType (fonttype 42)
    im = Image.open(png)
    assert im.info["dpi"] == pytest.approx((300, 300), abs=0.5)
    assert im.size[0] == pytest.approx(3.5 * 300, abs=2)   # one column wide


def test_turning_circle_figure_draws_the_manoeuvre():
    fig = figures.turning_circle()
    ax = fig.axes[0]
    east, north = ax.lines[0].get_xdata(), ax.lines[0].get_ydata()
    # the (100, 60) turn goes to starboard: east of the start, about 2 R = 13.7 m across
    assert east.max() == pytest.approx(2 * 6.85, rel=0.15)
    assert east.min() > -0.5
    assert north.max() - north.min() == pytest.approx(2 * 6.85, rel=0.15)
    assert "starboard" in ax.get_legend().get_texts()[0].get_text()


def test_unknown_figure_is_refused(tmp_path):
    with pytest.raises(ValueError, match="'nope'"):
        figures.export_all(tmp_path, ["nope"])
    assert figures.main(["nope", "--out", str(tmp_path)]) == 2
