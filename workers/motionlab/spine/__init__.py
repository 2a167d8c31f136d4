"""Spine-based deformable skeleton (dissertation chapter 8).

* :mod:`.markersets` - declared marker sets, the rigid 17-joint fit and the trunk control points
  (8.1.1), and left/right mirrored captures for training-data augmentation;
* :mod:`.representation` - the 8.1.2 data representation (base pose, length ratios, incremental
  rotations, their dynamics), the rigid-skeleton input features (calibrated to the take's mean
  pose) and the rest-pose template of 8.3 (:class:`~.representation.SpineTemplate`, placed on
  each body's rigid trunk line by :class:`~.representation.SpineAnchors`) that lets takes of
  unseen subjects be decoded without their own spine;
* :mod:`.learners` - the 8.2 learners and the final 8.3 model as scikit-learn estimators
  (with the 8.4.3 temporal query and binary pose questions as options, a ridge-regularised
  per-cluster read-out for unseen subjects and a single-frame path), the ridge baseline,
  blocked (optionally subject-grouped) cross-validation and the evaluation tables;
* :mod:`.ukf` - the unscented Kalman filter and an off-line smoother over time (8.3 step 5);
* :mod:`.exaggeration` - the squash-and-stretch knob (8.3, "Expressive Exaggeration").
"""
