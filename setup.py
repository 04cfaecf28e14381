"""Packages for setuptools, found rather than listed (the metadata is in pyproject.toml).

Every package under ``screwcli/`` is found; the top-level ``robots/`` (bundled textbook URDFs and the names table)
installs as the package ``screwcli.robots_data``. pyproject.toml cannot say both: its ``packages.find`` does not
combine with a package mapped from another directory.
"""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["screwcli", "screwcli.*"]), "screwcli.robots_data"],
    package_dir={"screwcli.robots_data": "robots"},
)
