"""Fig. 3: P(N/<N>) of two 3D packings, mu = 0.1 and 0.4
=====================================================

Spheres of the paper's material in a cylinder about 20 diameters wide at 4000 spheres (the width
scales as n^(1/3)), compressed by a constant load on the upper lid by contact dynamics, with friction
0.1 and 0.4 between spheres and none with the walls, relaxed to static equilibrium. The paper finds the
same exponential tail (beta ~ 1.4) for both.

Run: ``python examples/fig3_distribution.py`` (small size, a few minutes). ``contactopt reproduce fig3 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig3", size="small", out="examples_output/fig3")
print(markdown(report))
