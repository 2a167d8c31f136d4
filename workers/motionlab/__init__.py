"""motionlab: the pure numerical engine of Expressive Motion Studio.

Takes numpy arrays (or bytes / text for the readers) and returns numpy arrays. It never imports
Django, Celery or any backend code; import-linter enforces that in CI.

Conventions, stated once for the whole engine:

* Quaternions are ``(..., 4)`` float arrays in **w, x, y, z** order, as the dissertation writes
  them. scipy (x, y, z, w) and three.js (x, y, z, w) orders are converted only at the edges.
* A take's local rotations are ``(T, J, 4)``; positions are ``(T, J, 3)``.
* Public functions validate their inputs with ``np.asarray`` and raise ``ValueError`` naming the
  bad shape or value.
"""
