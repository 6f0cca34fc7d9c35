"""Fig. 4: forces in a thin layer of a 3D packing
==============================================

The mu = 0.4 packing of Fig. 3, cut in a slab three mean diameters thick: the forces between the
spheres of the slab are projected on its plane, as thick as the normal force and darker the nearer
they are to the viewer; dots are the centres.

Run: ``python examples/fig4_force_layer.py`` (small size, a few minutes). ``contactopt reproduce fig4 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig4", size="small", out="examples_output/fig4")
print(markdown(report))
