"""Fig. 2: P(N/<N>) of a static 2D packing, CD and MD
==================================================

The same biaxial compression as Fig. 1, once by contact dynamics (rigid disks) and once by molecular
dynamics (linear springs, the protocol's stiffness), each relaxed to static equilibrium. Both force
distributions are drawn on one plot: nearly uniform below the mean force and exponential above it,
exp(-beta N/<N>) with beta ~ 1.4 in the paper, and about 60 % of the contacts below the mean. The
report gives beta with its bootstrap error and fit range, the weak fraction, and the weak branch's
exponent (0 for a uniform density) for each engine.

Run: ``python examples/fig2_distribution.py`` (small size, a few minutes). ``contactopt reproduce fig2 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig2", size="small", out="examples_output/fig2")
print(markdown(report))
