"""A picture of the routed layout: the GDS drawn by KLayout (``klayout`` from PyPI, no
display needed). The GDS of this flow holds the routing and the cells' abstracts (their
pins and obstructions from the LEF; Debian's OSU package ships no cell layouts)."""

from pathlib import Path

__all__ = ["render"]


def render(gds, png, size=1200):
    """Draw ``gds`` into ``png`` (``size`` pixels wide, the height after the die's
    aspect), every layer, the texts hidden. Returns the PNG's path."""
    try:
        import klayout.lay as lay
    except ImportError as e:
        raise RuntimeError("drawing the layout needs KLayout's Python package: "
                           "pip install klayout (make asic installs it)") from e
    view = lay.LayoutView()
    view.set_config("background-color", "#ffffff")
    view.set_config("text-visible", "false")
    view.set_config("grid-visible", "false")
    view.set_config("ghost-cells-visible", "false")   # the cells without layout, unlabelled
    view.load_layout(str(gds), True)
    view.max_hier()
    view.zoom_fit()
    box = view.cellview(0).layout().top_cell().dbbox()
    height = max(1, round(size * box.height() / box.width())) if box.width() else size
    tmp = Path(png).with_suffix(".tmp.png")
    view.save_image(str(tmp), size, height)
    Path(tmp).replace(png)
    return str(png)
