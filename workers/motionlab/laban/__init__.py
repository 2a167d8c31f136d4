"""Laban Movement Analysis on motion takes (dissertation chapter 7).

Submodules, imported explicitly by their users (nothing is imported eagerly here):

* ``features`` / ``intensity`` - per-frame arm metric and speed features, LDA of intensity (7.4).
* ``interpolation`` - DTW-aligned slerp between low and high takes, alpha in [-2, 2] (7.5).
* ``style`` - frequency-band decomposition, mixing, equaliser gains, time normalisation and
  band regression of takes (7.3).
* ``personality`` - segmentation, style classification and Pullen-style transfer (7.6, 4.5).
* ``effort`` - Effort descriptors, the descriptor prior, a learned model and the knobs (7.1-7.5).
"""
