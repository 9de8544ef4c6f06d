# JupyterHub configuration of the glfx class hub on one machine: `jupyterhub -f deploy/jupyterhub_config.py`.
# Everything is set from GLFX_HUB_* environment variables (README, "A whole class"); deploy/glfx_hub.py reads and
# checks them and holds the spawners. The same file serves a real class (GLFX_HUB_MODE=system, the default) and
# make test-hub / make bench-class (GLFX_HUB_MODE=test).
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import glfx_hub  # noqa: E402

glfx_hub.configure(get_config())  # noqa: F821 (JupyterHub's config loader provides get_config)
