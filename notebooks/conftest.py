"""The notebooks' kernels draw with the inline backend, whatever backend the environment names.

The stored outputs of the notebooks were made with Jupyter's inline backend, which displays each
figure (an image and its ``text/plain`` repr). With ``MPLBACKEND=Agg`` set, as it often is on
headless machines and CI runners, a kernel would draw nothing, and a checked cell that shows a
figure would miss the outputs its stored version holds. The kernels nbval starts inherit this
process's environment, so naming the inline backend here, before any kernel starts, makes the
runs the same everywhere (``tests/test_notebook_backend.py`` checks it).
"""

import os

os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
