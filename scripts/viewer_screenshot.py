"""Take the docs' screenshots of the seed in the viewer, in Chromium (as the browser tests do).

    PYTHONPATH=src .venv/bin/python scripts/viewer_screenshot.py            # both
    PYTHONPATH=src .venv/bin/python scripts/viewer_screenshot.py --time 2.4

docs/viewer.png is the page as ``scene.save_html(...)`` writes it;
docs/viewer-live.png the live page (``live=True``) after the spring
stiffness ``k`` was moved to 90 N/m and the block started at 0.5 m, so it
shows the browser's own re-simulation.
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
    parser.add_argument("--out", type=Path, default=REPO / "docs")
    args = parser.parse_args()

    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    seed = scene(model, multidof_holonomic(model))
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, chromium.launched() as browser:
        shots = [("viewer.png", {}, 960, 640), ("viewer-live.png", {"live": True}, 1180, 700)]
        for name, options, width, height in shots:
            page_path = seed.save_html(Path(tmp) / name.replace(".png", ".html"),
                                       axes_arrow_length=1.0, trails=["bob"], autoplay=False,
                                       **options)
            watched = chromium.open_page(browser, page_path.as_uri(), width=width, height=height)
            page = watched.page
            if options.get("live"):
                page.wait_for_timeout(1000)          # the page's warm-up, as a reader's would be
                page.evaluate("multibodyViewer.setParameter('k', 90)")
                page.evaluate("multibodyViewer.setParameter('q1', 0.5)")
            page.evaluate(f"multibodyViewer.setTime({args.time})")
            page.wait_for_timeout(300)
            page.screenshot(path=str(args.out / name))
            if watched.console_errors:
                raise SystemExit(f"the page logged errors: {watched.console_errors}")
            page.close()
            print(f"wrote {args.out / name}")


if __name__ == "__main__":
    main()
