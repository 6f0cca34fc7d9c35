"""Fig. 7: P(N/<N>) of three sheared packings A, B, C
==================================================

The shear of Fig. 6 at one shear rate and three confining pressures decreasing from A to C, so that
the force-carrying coordination falls (paper: z = 2.4, 2.1, 1.6). The networks recorded at strains
0.3-0.4 are pooled per system. The paper finds the exponential tail's beta falling from 1.4 to 1 and
power-law weak forces N^-alpha with alpha growing from A to C, linked by Eq. 5,
beta^2 = (1 - alpha)(2 - alpha), which the report checks with the joint two-branch fit.

Run: ``python examples/fig7_distribution.py`` (small size, a few minutes). ``contactopt reproduce fig7 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig7", size="small", out="examples_output/fig7")
print(markdown(report))
