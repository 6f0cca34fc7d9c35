"""Fig. 9: the weak forces carry no shear stress
=============================================

Disks in a periodic cell are compressed isotropically and sheared with Lees--Edwards boundaries by
molecular dynamics; a network is recorded at every whole period. For each threshold xi the stress of
the forces below xi <N> gives q(xi)/p: it stays near zero up to xi = 1, so the weak forces carry
almost none of the shear stress, while they carry a share of the pressure p. The curve is the mean
over the recorded networks.

Run: ``python examples/fig9_q_over_p.py`` (small size, a few minutes). ``contactopt reproduce fig9 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig9", size="small", out="examples_output/fig9")
print(markdown(report))
