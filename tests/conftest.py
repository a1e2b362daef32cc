"""Fixtures shared by the whole suite: rendering an HTML report in headless Chromium."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ARTIFACTS = Path(__file__).resolve().parent / "artifacts"


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "headless_shell"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.fixture
def chromium_screenshot(tmp_path):
    """``shot(html_path, name) -> (image, colours)``: the page rendered in headless Chromium,
    as an RGB(A) array and the number of distinct RGB colours in it (a blank or error page has
    a handful; a page that drew its plots has hundreds).

    The screenshot is kept as a test artefact in ``tests/artifacts/<name>.png``. The test is
    skipped, saying why, where no Chromium binary is installed (``apt-get install chromium``).
    """
    chromium = _chromium()

    def shot(html: Path, name: str) -> tuple[np.ndarray, int]:
        if chromium is None:
            pytest.skip("no chromium binary (apt-get install chromium) to render the report")
        ARTIFACTS.mkdir(exist_ok=True)
        png = ARTIFACTS / f"{name}.png"
        png.unlink(missing_ok=True)
        done = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu",
                               "--hide-scrollbars", "--window-size=1300,1600",
                               f"--screenshot={png}", Path(html).as_uri()],
                              capture_output=True, timeout=120, cwd=tmp_path)
        print(f"{name} screenshot: {png}")
        assert png.is_file(), done.stderr.decode(errors="replace")[-2000:]
        import matplotlib.image

        image = matplotlib.image.imread(png)
        rgb = (image[..., :3] * 255).astype(np.uint8).reshape(-1, 3)
        return image, len(np.unique(rgb, axis=0))
    return shot
