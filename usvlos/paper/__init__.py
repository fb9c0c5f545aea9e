"""The paper's experiments: the fair law comparison, the parameter sweeps and the figure
registry of ``make figures``.

This subpackage builds on the library (paths, guidance, control, vessels, environment,
simulate, sweep, metrics, plotting); the library never imports it.
"""

__all__ = ["adaptation", "ardupilot", "claims", "comparison", "families", "figures",
           "regime_figures", "regimes", "stats", "sweep_figures", "tuning", "waypoint_nav"]
