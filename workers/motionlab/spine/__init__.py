"""Spine-based deformable skeleton (dissertation chapter 8).

* :mod:`.markersets` - declared marker sets, the rigid 17-joint fit and the trunk control points
  (8.1.1);
* :mod:`.representation` - the 8.1.2 data representation (base pose, length ratios, incremental
  rotations, their dynamics) and the rigid-skeleton input features;
* :mod:`.learners` - the 8.2 learners and the final 8.3 model as scikit-learn estimators,
  blocked time-series cross-validation and the evaluation tables;
* :mod:`.ukf` - the unscented Kalman filter and an off-line smoother over time (8.3 step 5);
* :mod:`.exaggeration` - the squash-and-stretch knob (8.3, "Expressive Exaggeration").
"""
