"""
The seed in 3D: an offline page in the docs
===========================================

PyDy's multidof-holonomic seed (a block on a spring and damper carrying a compound and a
simple pendulum, driven by a force and a torque) simulated over 10 s and drawn with
``multibody.viz``. The page is one self-contained HTML file: three.js, the viewer and the
motion are inside it, so it plays here, offline, in the frame below. Drag to turn it.
"""

# %%
# The ready-made seed and its ready-made scene (the shapes of PyDy's example).
import numpy as np
from IPython.display import IFrame

from multibody.models.multidof_holonomic import derive, multidof_holonomic
from multibody.viz.seed_scene import scene as seed_scene

model = derive()
sys = multidof_holonomic(model)
sys.times = np.linspace(0.0, 10.0, 301)
sys.integrate()
print(sys.results.to_dataframe().describe().loc[['min', 'max']].round(3))

# %%
# The page: written beside this example's page in the docs and shown in an iframe.
scene = seed_scene(model, sys)
scene.save_html('plot_seed_page_scene.html', axes_arrow_length=1.0, trails=['bob'])
IFrame('plot_seed_page_scene.html', width='100%', height=480)
