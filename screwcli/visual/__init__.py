"""The visual model: the meshes a URDF names, found (``package://``, ``file://``, relative paths) and, on request,
loaded with trimesh (``meshes``). The only part of screw that imports yourdfpy or trimesh; kinematics never does."""
