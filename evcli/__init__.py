"""evsim: energy use of a battery-electric vehicle over a drive cycle, backward and forward."""

__version__ = "0.1.0"
