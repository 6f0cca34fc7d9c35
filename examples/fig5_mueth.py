"""Fig. 5: the Mueth et al. fit of a 3D force distribution
=======================================================

The mu = 0.4 packing of Fig. 3 fitted by f(N) = a (1 - b e^{-N^2}) e^{-beta N} (N in units of <N>),
the form proposed by Mueth, Jaeger and Nagel; the paper finds b = 0.6 and beta = 1.35. The fit is by
maximum likelihood on the unbinned forces, with bootstrap errors.

Run: ``python examples/fig5_mueth.py`` (small size, a few minutes). ``contactopt reproduce fig5 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig5", size="small", out="examples_output/fig5")
print(markdown(report))
