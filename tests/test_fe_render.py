"""Off-screen rendering of a mode shape: a real PNG with a picture in it, no display."""

import matplotlib.image
import numpy as np
import pytest

from nlrom.fe.render import render_mode
from nlrom.fe.structured_mesh import annulus_mesh, box_mesh


def bending_field(nodes):
    """v = x^2 over the mesh: a cantilever-like bending shape, (n_nodes, dim)."""
    displacement = np.zeros_like(nodes)
    displacement[:, 1] = nodes[:, 0] ** 2
    return displacement


@pytest.mark.parametrize(
    "element_type, mesh",
    [
        ("tri6", lambda: annulus_mesh(0.03, 0.08, 2, 24)),
        ("tet10", lambda: box_mesh((0.1, 0.02, 0.01), (5, 2, 1), "tet10")),
    ],
)
def test_render_mode_writes_a_png_with_a_picture(element_type, mesh, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    nodes, elements = mesh()
    path = render_mode(
        nodes,
        elements,
        element_type,
        bending_field(nodes),
        "mode 4: 1234.5 Hz",
        tmp_path / "mode.png",
        window_size=(400, 300),
    )
    assert path.exists() and path.stat().st_size > 5000
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (300, 400)
    colours = np.unique(image[..., :3].reshape(-1, 3), axis=0)
    assert len(colours) > 50  # colour map, edges and text, not a blank frame


def test_render_mode_refuses_a_field_of_the_wrong_shape(tmp_path):
    nodes, elements = annulus_mesh(0.03, 0.08, 1, 12)
    with pytest.raises(ValueError, match="displacement must have shape"):
        render_mode(nodes, elements, "tri6", np.zeros((3, 2)), "x", tmp_path / "m.png")
