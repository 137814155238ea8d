"""Write the documentation's screenshots of the 3-D view (docs/images/view-*.png) with headless Chromium.

Run ``.venv/bin/python docs/screenshots.py`` after changing the view; the pages are the ones ``twor-sym view``
writes, at the joint values below.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from twor_sym import TwoR, models  # noqa: E402
from twor_sym.view import view_html  # noqa: E402

SHOTS = {
    "view-twor.png": (TwoR(), [0.6, 0.9]),
    "view-puma560.png": (models.puma560(), [0.4, -0.6, 0.5, 0.3, 0.8, 0.0]),
    "view-panda.png": (models.panda(), [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6]),
}


def main() -> int:
    """Write every screenshot; 1 when Chromium is missing."""
    chromium = shutil.which("chromium")
    if chromium is None:
        print("chromium is not installed: apt-get install chromium", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        for name, (arm, q) in SHOTS.items():
            page = Path(tmp) / "view.html"
            page.write_text(view_html(arm, q0=q))
            out = ROOT / "docs" / "images" / name
            subprocess.run(
                [chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                 "--window-size=1080,620", f"--screenshot={out}", f"file://{page}"],
                check=True, capture_output=True, timeout=120,
            )  # fmt: skip
            print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
