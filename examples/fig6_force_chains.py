"""Fig. 6: force chains of a biaxially sheared packing
===================================================

A packing prepared by biaxial compression at the confining pressure of system A is sheared by the
fast inward motion of one wall while the top wall stays loaded, by contact dynamics. The picture is a
network recorded late in the shear (strain 0.3-0.4).

Run: ``python examples/fig6_force_chains.py`` (small size, a few minutes). ``contactopt reproduce fig6 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig6", size="small", out="examples_output/fig6")
print(markdown(report))
