"""Reading a robot: strict numbers (``parse``), bytes from a path, a name or stdin (``source``), the names table
(``robots``), the strict URDF reader (``loader``) and the :class:`Chain` it builds (``chain``), which answers
through the kinematics layer below."""
