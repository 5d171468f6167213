"""The applications on top of the library: the paper's scenario, figures, the command line.

It holds the paper's section 5 scenario (:mod:`~pcontrol.apps.paper`, ``pcontrol
reproduce``), the figures (:mod:`~pcontrol.apps.plotting`, matplotlib) and the ``pcontrol``
command (:mod:`~pcontrol.apps.cli`). It may import every layer below; nothing imports it.
"""
