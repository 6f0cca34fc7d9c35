"""Fig. 1: force chains of a biaxially compressed packing (CD)
===========================================================

Disks with the paper's material (radii uniform in [3.7, 7.5] mm, mu = 0.4 between disks, 0 with the
walls, e_n = 0.2, no gravity) are compressed biaxially by contact dynamics (Moreau--Jean, rigid
particles): the top wall carries a constant load, the right wall moves inwards until the two stresses
balance, then the packing relaxes to static equilibrium. The picture draws every force-carrying contact
as a segment as thick as its normal force. The paper's Fig. 1 has 4000 disks (``--size paper``).

Run: ``python examples/fig1_force_chains.py`` (small size, a few minutes). ``contactopt reproduce fig1 --size paper
--resume`` runs the paper's size and continues after an interruption. Both write the figure, the networks
and ``report.md`` / ``report.json``, every measured value beside the paper's.
"""

from contactopt.reproduce import reproduce
from contactopt.reproduce.report import markdown

report = reproduce("fig1", size="small", out="examples_output/fig1")
print(markdown(report))
