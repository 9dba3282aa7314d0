"""The gallery's order: from first steps to advanced (sphinx-gallery's ``within_subsection_order``).

sphinx-gallery sorts a gallery's examples with this class: it is built with the
gallery's folder, then called with each file name. An example not listed here
goes at the end, in file-name order, and ``tests/test_docs_sources.py`` fails
so that it gets its place.
"""

from __future__ import annotations

ORDER = [
    "plot_first_steps.py", "plot_seed_pydy_port.py", "plot_three_formulations.py",
    "plot_specified_inputs.py", "plot_outputs_events.py", "plot_seed_page.py",
    "plot_live_page.py", "plot_four_bar.py", "plot_rolling_disc.py",
    "plot_linearization_lqr.py", "plot_bicycle_eigenvalues.py", "plot_stiff_systems.py",
    "plot_bouncing_ball.py", "plot_compliant_contact.py",
    "plot_n_link_pendulum.py", "plot_sweep_xarray.py", "plot_sweep_dask.py",
    "plot_identification.py", "plot_swing_up.py",
]


class GalleryOrder:
    """Sort key: an example's place in :data:`ORDER`, then its file name."""

    def __init__(self, src_dir: str) -> None:
        self.src_dir = src_dir

    def __call__(self, filename: str) -> tuple[int, str]:
        return (ORDER.index(filename) if filename in ORDER else len(ORDER), filename)

    def __repr__(self) -> str:          # sphinx-gallery compares configs by repr across builds
        return "GalleryOrder()"
