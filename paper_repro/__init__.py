"""paper-repro: a reproducible verification of Labbadi, Polyakov & Efimov,
"Accelerated Stabilization of Switched Linear MIMO Systems using Generalized Homogeneity".

Pipeline (one module per concept):
model -> homogeneity (dilation) -> hnorm -> synthesis -> controller -> simulate -> bounds, decay, disturbance, dwell -> audit / figures.
"""

__version__ = "0.1.0"
