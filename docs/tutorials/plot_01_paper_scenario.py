"""
The paper's scenario
====================

placeholder
"""

import pcontrol

print(pcontrol.load_robot("redundant_2dof"))
