"""Fig. 8: the transfer relaxation on a triangular lattice
=======================================================

Equal disks on a triangular contact network with 10 % of the contacts removed at random, the top wall
loaded, the other walls fixed (the paper's Fig. 8 has 15 000 disks: ``--size paper``). The paper's
transfer relaxation, started from zero forces, runs to a precision of 1e-3 <N>. The network is
hyperstatic: its static forces are not unique, and the report gives beta for every member of the
admissible set a method selects (the relaxation's, Clarabel's interior point, the minimum-norm forces,
HiGHS's LP vertex) beside the paper's value, with the range of the sampled contacts' forces over the
whole set.

Run: ``python examples/fig8_transfer.py`` (small size, a few minutes). ``contactopt reproduce fig8 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig8", size="small", out="examples_output/fig8")
print(markdown(report))
