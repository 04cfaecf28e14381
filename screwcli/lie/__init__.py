"""The mathematics of rigid motion, batched over leading axes (MLS chapter 2): ``so3``, ``se3``, ``quaternion``,
``euler``, ``screws`` and ``velocity``. Arrays in, arrays out; nothing here knows of a robot."""
