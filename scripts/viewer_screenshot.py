"""Take docs/viewer.png: the seed's animation in the viewer, in Chromium (as the browser tests do).

    .venv/bin/python scripts/viewer_screenshot.py [--time 2.4] [--out docs/viewer.png]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "viz"))

import chromium  # noqa: E402  (the browser tests' launcher)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time", type=float, default=2.4, help="simulation time shown (s)")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "viewer.png")
    args = parser.parse_args()

    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    seed = scene(model, multidof_holonomic(model))
    with tempfile.TemporaryDirectory() as tmp:
        page_path = seed.save_html(Path(tmp) / "seed.html", axes_arrow_length=1.0,
                                   trails=["bob"], autoplay=False)
        with chromium.launched() as browser:
            watched = chromium.open_page(browser, page_path.as_uri(), width=960, height=640)
            watched.page.evaluate(f"multibodyViewer.setTime({args.time})")
            watched.page.wait_for_timeout(200)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            watched.page.screenshot(path=str(args.out))
            if watched.console_errors:
                raise SystemExit(f"the page logged errors: {watched.console_errors}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
