"""Analyses of a loaded chain: singularities (``singularity``, ``cases``, ``prefilter``), workspace scans
(``scan``, ``gridmap``), URDF findings (``validate``), comparison of two robots (``diff``), export to Modern
Robotics (``export``) and the geometry of a picture (``scene``)."""
